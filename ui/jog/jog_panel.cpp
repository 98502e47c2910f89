// JogPanel: turns button presses and held keys into RobotSession jog commands; shows the session's
// position and switches.
#include "ui/jog/jog_panel.h"

#include "core/program/generator.h"
#include "device/robot_session.h"
#include "ui/common/lamp.h"
#include "ui/common/message_label.h"

#include <QAction>
#include <QButtonGroup>
#include <QDoubleSpinBox>
#include <QFontDatabase>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QPainter>
#include <QPushButton>
#include <QRadioButton>
#include <QSlider>
#include <QTimer>
#include <QToolButton>
#include <QVBoxLayout>

namespace delta::ui {

JogPad::JogPad(QWidget* parent) : QWidget(parent), release_(new QTimer(this)) {
    setObjectName(QStringLiteral("jogPad"));
    release_->setSingleShot(true);
    release_->setInterval(kRepeatGraceMs);
    connect(release_, &QTimer::timeout, this, &JogPad::endHold);
    setFocusPolicy(Qt::StrongFocus);
    setToolTip(tr("Click here, then jog with the arrow keys (X/Y) and Page Up/Down (Z)"));
}

Eigen::Vector3d JogPad::directionForKey(int key) {
    switch (key) {
    case Qt::Key_Left:
        return {-1, 0, 0};
    case Qt::Key_Right:
        return {1, 0, 0};
    case Qt::Key_Up:
        return {0, 1, 0};
    case Qt::Key_Down:
        return {0, -1, 0};
    case Qt::Key_PageUp:
        return {0, 0, 1};
    case Qt::Key_PageDown:
        return {0, 0, -1};
    default:
        return Eigen::Vector3d::Zero();
    }
}

void JogPad::keyPressEvent(QKeyEvent* event) {
    const Eigen::Vector3d d = directionForKey(event->key());
    if (d.isZero()) {
        QWidget::keyPressEvent(event);
        return;
    }
    event->accept();
    if (heldKey_ == event->key()) {
        release_->stop(); // the press of an auto-repeat pair: the key is still held
        return;
    }
    if (event->isAutoRepeat() || heldKey_ != 0)
        return;
    heldKey_ = event->key();
    emit jogPressed(d);
}

void JogPad::endHold() {
    release_->stop();
    if (heldKey_ == 0)
        return;
    heldKey_ = 0;
    emit jogReleased();
}

void JogPad::keyReleaseEvent(QKeyEvent* event) {
    if (directionForKey(event->key()).isZero()) {
        QWidget::keyReleaseEvent(event);
        return;
    }
    event->accept();
    if (event->isAutoRepeat() || event->key() != heldKey_)
        return;
    release_->start(); // endHold() unless the key's auto-repeat press follows
}

void JogPad::focusInEvent(QFocusEvent* event) {
    update();
    QWidget::focusInEvent(event);
}

void JogPad::focusOutEvent(QFocusEvent* event) {
    // A key released while focus is elsewhere never reaches us: stop now.
    endHold();
    update();
    QWidget::focusOutEvent(event);
}

void JogPad::paintEvent(QPaintEvent*) {
    QPainter p(this);
    const bool active = hasFocus();
    p.setPen(QPen(active ? QColor(0x20, 0x80, 0x20) : QColor(0xb0, 0xb0, 0xb0), active ? 2 : 1,
                  active ? Qt::SolidLine : Qt::DashLine));
    p.setBrush(active ? QColor(0xe8, 0xf6, 0xe4) : palette().color(QPalette::Window));
    p.drawRoundedRect(rect().adjusted(1, 1, -2, -2), 6, 6);
    p.setPen(active ? QColor(0x20, 0x70, 0x20) : QColor(0x80, 0x80, 0x80));
    QFont f = font();
    f.setPointSizeF(f.pointSizeF() * 0.85);
    p.setFont(f);
    p.drawText(rect().adjusted(6, 2, -6, -4), Qt::AlignBottom | Qt::AlignHCenter,
               active ? tr("Keyboard jog active: arrows X/Y, PgUp/PgDn Z") : tr("Click to jog with the keyboard"));
}

JogPanel::JogPanel(device::RobotSession* session, const RobotProfile& profile, QWidget* parent)
    : QWidget(parent), session_(session), profile_(profile), pad_(new JogPad(this)), steps_(new QButtonGroup(this)),
      feed_(new QSlider(Qt::Horizontal, this)), feedLabel_(new QLabel(this)), xyz_(new QLabel(this)),
      counts_(new QLabel(this)), message_(new MessageLabel(3, this)), runnerStep_(new QDoubleSpinBox(this)) {
    setObjectName(QStringLiteral("jogPanel"));
    createActions();
    // Built in this order (the keyboard focus follows it), laid out as the dock shows them.
    QHBoxLayout* stepRow = buildStepRow();
    buildPad();
    QHBoxLayout* feedRow = buildFeedRow();
    auto* runnerToggle = new QToolButton(this);
    auto* runnerBox = new QGroupBox(this);
    buildRunnerJog(runnerToggle, runnerBox);
    QHBoxLayout* gripRow = buildGripRow();
    QHBoxLayout* lamps = buildReadouts();

    auto* layout = new QVBoxLayout(this);
    layout->addLayout(stepRow);
    layout->addWidget(pad_);
    layout->addLayout(feedRow);
    layout->addWidget(xyz_);
    layout->addWidget(counts_);
    layout->addLayout(lamps);
    layout->addWidget(message_);
    layout->addLayout(gripRow);
    layout->addWidget(runnerToggle);
    layout->addWidget(runnerBox);
    layout->addStretch(1);

    connect(session_, &device::RobotSession::positionChanged, this, &JogPanel::updatePosition);
    connect(session_, &device::RobotSession::switchesChanged, this, &JogPanel::updateSwitches);
    connect(session_, &device::RobotSession::commandFailed, this,
            [this](const QString&, const QString& reason) { showResult(false, reason); });
    connect(session_, &device::RobotSession::stateChanged, this, &JogPanel::updateState);
    updatePosition();
    updateState();
}

void JogPanel::createActions() {
    home_ = new QAction(tr("&Home"), this);
    home_->setObjectName(QStringLiteral("actionHome"));
    home_->setShortcut(QKeySequence(tr("Ctrl+H")));
    home_->setToolTip(tr("Home all columns (G28) (Ctrl+H)"));
    gripOpen_ = new QAction(tr("Gripper &open"), this);
    gripOpen_->setShortcut(QKeySequence(tr("Ctrl+[")));
    gripClose_ = new QAction(tr("Gripper c&lose"), this);
    gripClose_->setShortcut(QKeySequence(tr("Ctrl+]")));
    connect(home_, &QAction::triggered, this, [this] {
        const device::Result r = session_->home();
        showResult(r.ok(), r.message());
    });
    connect(gripOpen_, &QAction::triggered, this, [this] {
        const device::Result r = session_->gripper(PickPlaceOptions{}.releaseAngleDeg);
        showResult(r.ok(), r.message());
    });
    connect(gripClose_, &QAction::triggered, this, [this] {
        const device::Result r = session_->gripper(PickPlaceOptions{}.gripAngleDeg);
        showResult(r.ok(), r.message());
    });
}

QHBoxLayout* JogPanel::buildStepRow() {
    // Step size: 0.1 / 1 / 10 mm or continuous while held.
    auto* stepRow = new QHBoxLayout;
    stepRow->addWidget(new QLabel(tr("Step:"), this));
    int id = 0;
    for (const QString& s : {tr("0.1 mm"), tr("1 mm"), tr("10 mm"), tr("Hold")}) {
        auto* b = new QRadioButton(s, this);
        b->setObjectName(QStringLiteral("step%1").arg(id));
        steps_->addButton(b, id++);
        stepRow->addWidget(b);
    }
    steps_->button(1)->setChecked(true);
    stepRow->addStretch(1);

    return stepRow;
}

void JogPanel::buildPad() {
    // The pad: X/Y cross and Z column.
    auto* grid = new QGridLayout(pad_);
    grid->setContentsMargins(10, 10, 10, 24);
    grid->addWidget(jogButton(tr("Y+"), {0, 1, 0}, QStringLiteral("jogYPlus")), 0, 1);
    grid->addWidget(jogButton(tr("X−"), {-1, 0, 0}, QStringLiteral("jogXMinus")), 1, 0);
    grid->addWidget(jogButton(tr("X+"), {1, 0, 0}, QStringLiteral("jogXPlus")), 1, 2);
    grid->addWidget(jogButton(tr("Y−"), {0, -1, 0}, QStringLiteral("jogYMinus")), 2, 1);
    grid->addWidget(jogButton(tr("Z+"), {0, 0, 1}, QStringLiteral("jogZPlus")), 0, 4);
    grid->addWidget(jogButton(tr("Z−"), {0, 0, -1}, QStringLiteral("jogZMinus")), 2, 4);
    auto* homeButton = new QPushButton(tr("Home"), pad_);
    homeButton->setObjectName(QStringLiteral("homeButton"));
    homeButton->setFocusPolicy(Qt::NoFocus);
    connect(homeButton, &QPushButton::clicked, home_, &QAction::trigger);
    grid->addWidget(homeButton, 1, 1);
    motionButtons_ << homeButton;
    grid->setColumnMinimumWidth(3, 12);
    connect(pad_, &JogPad::jogPressed, this, &JogPanel::jogStart);
    connect(pad_, &JogPad::jogReleased, this, &JogPanel::jogEnd);
}

QHBoxLayout* JogPanel::buildFeedRow() {
    feed_->setRange(1, 100);
    feed_->setValue(20);
    feed_->setObjectName(QStringLiteral("feedSlider"));
    auto* feedRow = new QHBoxLayout;
    feedRow->addWidget(new QLabel(tr("Feed:"), this));
    feedRow->addWidget(feed_, 1);
    feedRow->addWidget(feedLabel_);
    const auto feedText = [this] { feedLabel_->setText(tr("%1 mm/s").arg(feed_->value())); };
    connect(feed_, &QSlider::valueChanged, this, feedText);
    feedText();

    return feedRow;
}

void JogPanel::buildRunnerJog(QToolButton* runnerToggle, QGroupBox* runnerBox) {
    // Single-runner jog for maintenance: folded away until asked for (the dock stays short).
    runnerToggle->setObjectName(QStringLiteral("runnerJogToggle"));
    runnerToggle->setText(tr("Runner jog (maintenance)"));
    runnerToggle->setCheckable(true);
    runnerToggle->setToolButtonStyle(Qt::ToolButtonTextBesideIcon);
    runnerToggle->setArrowType(Qt::RightArrow);
    runnerToggle->setAutoRaise(true);
    runnerBox->setObjectName(QStringLiteral("runnerJogBox"));
    runnerBox->setVisible(false);
    connect(runnerToggle, &QToolButton::toggled, this, [runnerToggle, runnerBox](bool open) {
        runnerToggle->setArrowType(open ? Qt::DownArrow : Qt::RightArrow);
        runnerBox->setVisible(open);
    });
    auto* runnerGrid = new QGridLayout(runnerBox);
    runnerStep_->setRange(0.1, 50);
    runnerStep_->setValue(1);
    runnerStep_->setSuffix(tr(" mm"));
    runnerGrid->addWidget(new QLabel(tr("Step:"), runnerBox), 0, 0);
    runnerGrid->addWidget(runnerStep_, 0, 1, 1, 2);
    for (int c = 0; c < kColumnCount; ++c) {
        const QString name = QString::fromLatin1(kColumnNames[c]);
        runnerGrid->addWidget(new QLabel(tr("Column %1").arg(name), runnerBox), c + 1, 0);
        for (int sign : {-1, 1}) {
            // Up means a smaller drop (towards the top switch).
            auto* b = new QPushButton(sign < 0 ? tr("Up") : tr("Down"), runnerBox);
            b->setObjectName(
                QStringLiteral("runner%1%2").arg(name, sign < 0 ? QStringLiteral("Up") : QStringLiteral("Down")));
            connect(b, &QPushButton::clicked, this, [this, c, sign] {
                const device::Result r = session_->jogRunner(c, sign * runnerStep_->value(), feedMmPerS());
                showResult(r.ok(), r.message());
            });
            runnerGrid->addWidget(b, c + 1, sign < 0 ? 1 : 2);
            motionButtons_ << b;
        }
    }
}

QHBoxLayout* JogPanel::buildGripRow() {
    auto* gripRow = new QHBoxLayout;
    gripRow->addWidget(new QLabel(tr("Gripper:"), this));
    for (QAction* a : {gripOpen_, gripClose_}) {
        auto* b = new QPushButton(a->text().remove(QLatin1Char('&')), this);
        connect(b, &QPushButton::clicked, a, &QAction::trigger);
        gripRow->addWidget(b);
        motionButtons_ << b;
    }
    gripRow->addStretch(1);

    return gripRow;
}

QHBoxLayout* JogPanel::buildReadouts() {
    const QFont mono = QFontDatabase::systemFont(QFontDatabase::FixedFont);
    xyz_->setFont(mono);
    counts_->setFont(mono);
    xyz_->setObjectName(QStringLiteral("jogXyz"));
    counts_->setObjectName(QStringLiteral("jogCounts"));
    auto* lamps = new QHBoxLayout;
    lamps->addWidget(new QLabel(tr("Limit switches:"), this));
    for (int c = 0; c < kColumnCount; ++c) {
        auto* lamp = new Lamp(QString::fromLatin1(kColumnNames[c]), this);
        lamp->setObjectName(QStringLiteral("switchLamp%1").arg(QString::fromLatin1(kColumnNames[c])));
        lamp->setToolTip(tr("Green: open; red: pressed (or a broken wire)"));
        switches_ << lamp;
        lamps->addWidget(lamp);
    }
    lamps->addStretch(1);
    message_->setObjectName(QStringLiteral("jogMessage"));

    return lamps;
}

QPushButton* JogPanel::jogButton(const QString& text, const Eigen::Vector3d& direction, const QString& name) {
    auto* b = new QPushButton(text, pad_);
    b->setObjectName(name);
    b->setFocusPolicy(Qt::NoFocus); // the pad keeps the keyboard focus
    b->setMinimumSize(44, 32);
    connect(b, &QPushButton::pressed, this, [this, direction] {
        pad_->setFocus(Qt::OtherFocusReason);
        jogStart(direction);
    });
    connect(b, &QPushButton::released, this, &JogPanel::jogEnd);
    motionButtons_ << b;
    return b;
}

QList<QAction*> JogPanel::menuActions() const {
    return {home_, gripOpen_, gripClose_};
}
QList<QAction*> JogPanel::toolBarActions() const {
    return {home_};
}

double JogPanel::stepMm() const {
    static constexpr double kSteps[] = {0.1, 1.0, 10.0, 0.0};
    const int id = steps_->checkedId();
    return id >= 0 && id < 4 ? kSteps[id] : 1.0;
}

void JogPanel::setStepMm(double stepMm) {
    const int id = stepMm <= 0 ? 3 : stepMm < 0.5 ? 0 : stepMm < 5 ? 1 : 2;
    steps_->button(id)->setChecked(true);
}

double JogPanel::feedMmPerS() const {
    return feed_->value();
}

QString JogPanel::lastMessage() const {
    return message_->message();
}

void JogPanel::jogStart(const Eigen::Vector3d& direction) {
    const double step = stepMm();
    device::Result r;
    if (step > 0) {
        const Eigen::Vector3d d = direction * step;
        r = session_->jogBy(d.x(), d.y(), d.z(), feedMmPerS());
    } else {
        r = session_->jogStart(direction.x(), direction.y(), direction.z(), feedMmPerS());
        continuousActive_ = r.ok();
    }
    showResult(r.ok(), r.message());
}

void JogPanel::jogEnd() {
    if (!continuousActive_)
        return;
    continuousActive_ = false;
    session_->jogStop();
}

void JogPanel::showResult(bool ok, const QString& message) {
    message_->setStyleSheet(ok ? QString() : QStringLiteral("color: #b01818;"));
    message_->setMessage(ok ? QString() : message);
}

void JogPanel::updatePosition() {
    const device::RobotPosition& p = session_->position();
    if (session_->positionKnown())
        xyz_->setText(tr("X %1  Y %2  Z %3 mm").arg(p.xMm, 8, 'f', 2).arg(p.yMm, 8, 'f', 2).arg(p.zMm, 8, 'f', 2));
    else
        xyz_->setText(session_->countsKnown() ? tr("X —  Y —  Z — (not homed)")
                                              : tr("X —  Y —  Z — (position unknown)"));
    counts_->setText(session_->countsKnown()
                         ? tr("Counts A %1  B %2  C %3").arg(p.counts[0], 6).arg(p.counts[1], 6).arg(p.counts[2], 6)
                         : tr("Counts A —  B —  C —"));
}

void JogPanel::updateSwitches(const device::SwitchStates& switches) {
    for (int i = 0; i < kColumnCount; ++i) {
        if (switches.known)
            switches_[i]->setOn(switches.triggered[size_t(i)]);
        else
            switches_[i]->setUnknown();
    }
}

void JogPanel::updateState() {
    const bool connected = session_->state() != device::RobotState::Disconnected;
    for (QPushButton* b : std::as_const(motionButtons_))
        b->setEnabled(connected);
    home_->setEnabled(connected);
    gripOpen_->setEnabled(connected);
    gripClose_->setEnabled(connected);
    if (!connected) {
        continuousActive_ = false;
        updateSwitches(session_->switches()); // unknown again
        updatePosition();
    }
}

} // namespace delta::ui
