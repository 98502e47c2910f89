// ConnectionPanel: port discovery and the connect/disconnect controls over RobotSession.
#include "ui/connection/connection_panel.h"

#include "device/port_discovery.h"
#include "device/robot_session.h"
#ifdef DELTA_HAVE_SIM_ROBOT
#include "device/sim_transport.h"
#endif

#include <QAction>
#include <QComboBox>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSettings>
#include <QVBoxLayout>

namespace delta::ui {

ConnectionPanel::ConnectionPanel(device::RobotSession* session, QWidget* parent)
    : QWidget(parent), session_(session), ports_(new QComboBox(this)), baud_(new QComboBox(this)),
      refresh_(new QPushButton(tr("Refresh"), this)), connectButton_(new QPushButton(this)),
      clearButton_(new QPushButton(tr("Clear alarm"), this)), status_(new QLabel(this)), firmware_(new QLabel(this)),
      error_(new QLabel(this)) {
    setObjectName(QStringLiteral("connectionPanel"));
    ports_->setObjectName(QStringLiteral("portCombo"));
    ports_->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
    ports_->setMinimumContentsLength(16);
    baud_->setObjectName(QStringLiteral("baudCombo"));
    for (int b : {115200, 250000, 57600, 9600})
        baud_->addItem(QString::number(b), b);
    connectButton_->setObjectName(QStringLiteral("connectButton"));
    firmware_->setWordWrap(true);
    firmware_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    error_->setWordWrap(true);
    error_->setStyleSheet(QStringLiteral("color: #b01818;"));
    error_->setObjectName(QStringLiteral("connectionError"));

    connect_ = new QAction(tr("&Connect"), this);
    connect_->setObjectName(QStringLiteral("actionConnect"));
    connect_->setShortcut(QKeySequence(tr("Ctrl+K")));
    clearAlarm_ = new QAction(tr("C&lear alarm"), this);
    clearAlarm_->setObjectName(QStringLiteral("actionClearAlarm"));
    clearAlarm_->setShortcut(QKeySequence(tr("Ctrl+L")));
    clearAlarm_->setToolTip(tr("Clear the alarm or error (M999); home again afterwards"));
    refreshAction_ = new QAction(tr("Refresh ports"), this);
    refreshAction_->setShortcut(QKeySequence(tr("Ctrl+Shift+R")));

    auto* portRow = new QHBoxLayout;
    portRow->addWidget(ports_, 1);
    portRow->addWidget(refresh_);
    auto* form = new QFormLayout;
    form->addRow(tr("Port:"), portRow);
    form->addRow(tr("Baud:"), baud_);
    auto* buttons = new QHBoxLayout;
    buttons->addWidget(connectButton_);
    buttons->addWidget(clearButton_);
    auto* layout = new QVBoxLayout(this);
    layout->addLayout(form);
    layout->addLayout(buttons);
    layout->addWidget(status_);
    layout->addWidget(firmware_);
    layout->addWidget(error_);
    layout->addStretch(1);

    connect(refresh_, &QPushButton::clicked, this, &ConnectionPanel::refreshPorts);
    connect(refreshAction_, &QAction::triggered, this, &ConnectionPanel::refreshPorts);
    connect(connectButton_, &QPushButton::clicked, this, &ConnectionPanel::toggleConnection);
    connect(connect_, &QAction::triggered, this, &ConnectionPanel::toggleConnection);
    const auto clear = [this] {
        const device::Result r = session_->clearAlarm();
        error_->setText(r ? QString() : r.message());
    };
    connect(clearButton_, &QPushButton::clicked, this, clear);
    connect(clearAlarm_, &QAction::triggered, this, clear);
    connect(session_, &device::RobotSession::stateChanged, this, &ConnectionPanel::updateState);
    connect(session_, &device::RobotSession::connectionFailed, this, [this](const QString& reason) {
        error_->setText(reason);
        updateState();
    });
    refreshPorts();
    loadSettings();
    updateState();
}

QList<QAction*> ConnectionPanel::menuActions() const {
    return {connect_, refreshAction_, clearAlarm_};
}
QList<QAction*> ConnectionPanel::toolBarActions() const {
    return {connect_, clearAlarm_};
}

QString ConnectionPanel::selectedPort() const {
    return ports_->currentData().toString();
}
int ConnectionPanel::selectedBaud() const {
    return baud_->currentData().toInt();
}

void ConnectionPanel::selectPort(const QString& id) {
    const int i = ports_->findData(id);
    if (i >= 0)
        ports_->setCurrentIndex(i);
}

void ConnectionPanel::refreshPorts() {
    const QString current = selectedPort();
    ports_->clear();
    for (const device::PortInfo& p : device::discoverPorts()) {
        ports_->addItem(p.label, p.id);
        ports_->setItemData(ports_->count() - 1, p.description, Qt::ToolTipRole);
    }
    selectPort(current.isEmpty() ? device::kSimulatedPortId : current);
}

void ConnectionPanel::loadSettings() {
    QSettings settings;
    selectPort(settings.value(QStringLiteral("robot/port"), device::kSimulatedPortId).toString());
    const int b = baud_->findData(settings.value(QStringLiteral("robot/baud"), 115200).toInt());
    if (b >= 0)
        baud_->setCurrentIndex(b);
}

void ConnectionPanel::saveSettings() const {
    QSettings settings;
    settings.setValue(QStringLiteral("robot/port"), selectedPort());
    settings.setValue(QStringLiteral("robot/baud"), selectedBaud());
}

void ConnectionPanel::toggleConnection() {
    error_->clear();
    if (session_->state() != device::RobotState::Disconnected) {
        session_->disconnectFromRobot();
        return;
    }
    saveSettings();
    device::Result r;
#ifdef DELTA_HAVE_SIM_ROBOT
    if (selectedPort() == device::kSimulatedPortId && simulationSpeed_ != 1.0) {
        device::SimTransport::Options options;
        options.speed = simulationSpeed_;
        r = session_->connectTransport(std::make_unique<device::SimTransport>(options));
    } else
#endif
        r = session_->connectTo(selectedPort(), selectedBaud());
    if (!r)
        error_->setText(r.message());
    updateState();
}

void ConnectionPanel::updateState() {
    const auto state = session_->state();
    const bool disconnected = state == device::RobotState::Disconnected;
    const QString text = disconnected ? tr("&Connect") : tr("&Disconnect");
    connect_->setText(text);
    connectButton_->setText(QString(text).remove(QLatin1Char('&')));
    ports_->setEnabled(disconnected);
    baud_->setEnabled(disconnected);
    refresh_->setEnabled(disconnected);
    const bool alarm = state == device::RobotState::Alarm;
    clearButton_->setEnabled(!disconnected);
    clearAlarm_->setEnabled(!disconnected);
    clearButton_->setStyleSheet(alarm ? QStringLiteral("font-weight: bold; color: #b01818;") : QString());
    status_->setText(
        disconnected
            ? tr("Not connected")
            : tr("Connected to %1").arg(session_->transport() ? session_->transport()->description() : QString()));
    const device::FirmwareInfo& fw = session_->firmware();
    firmware_->setText(disconnected || fw.firmwareName.isEmpty()
                           ? QString()
                           : tr("Firmware: %1 (%2 dialect), protocol %3%4")
                                 .arg(fw.firmwareName, session_->dialect().name(),
                                      fw.protocolVersion.isEmpty() ? tr("not reported") : fw.protocolVersion)
                                 .arg(fw.crc16 ? tr(", CRC framing") : QString()));
}

} // namespace delta::ui
