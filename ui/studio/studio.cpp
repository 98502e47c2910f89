// Studio: the application's set-up and the composition of the window over the session.
#include "ui/studio/studio.h"

#include "device/job_streamer.h"
#include "device/port_discovery.h"
#include "device/robot_session.h"
#include "ui/connection/connection_panel.h"
#include "ui/sketch/sketch_document.h"
#include "ui/sketch/sketch_model.h"
#include "ui/studio/docks.h"
#include "ui/studio/robot_profile_offer.h"

#include <QApplication>
#include <QIcon>
#include <QLibraryInfo>
#include <QLocale>
#include <QMessageBox>
#include <QSettings>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTimer>
#include <QTranslator>

namespace delta::ui {

void setUpStudioApplication(const QString& version) {
    QApplication::setOrganizationName(QStringLiteral("DeltaStudio"));
    QApplication::setApplicationName(QStringLiteral("DeltaStudio"));
    QApplication::setApplicationVersion(version);
    QApplication::setWindowIcon(QIcon(QStringLiteral(":/deltastudio/icons/deltastudio.svg")));
    QApplication::setDesktopFileName(QStringLiteral("deltastudio"));

    auto* qtTranslator = new QTranslator(qApp);
    if (qtTranslator->load(QLocale(), QStringLiteral("qtbase"), QStringLiteral("_"),
                           QLibraryInfo::path(QLibraryInfo::TranslationsPath)))
        QApplication::installTranslator(qtTranslator);
    auto* appTranslator = new QTranslator(qApp);
    if (appTranslator->load(QLocale(), QStringLiteral("deltastudio"), QStringLiteral("_"),
                            QApplication::applicationDirPath() + QStringLiteral("/../share/deltastudio/translations")))
        QApplication::installTranslator(appTranslator);
}

Studio::Studio(const QString& profilePath, double simSpeed) {
    QSettings settings;
    firstStart_ = !settings.contains(QStringLiteral("robot/port"));
    services_.profilePath =
        profilePath.isEmpty() ? settings.value(QStringLiteral("robot/profile")).toString() : profilePath;
    if (services_.profilePath.isEmpty())
        services_.profilePath = QString::fromStdString(defaultProfilePath());
    if (!services_.profilePath.isEmpty()) {
        const ProfileLoad load = loadProfileFile(services_.profilePath.toStdString());
        if (load.profile) {
            services_.profile = *load.profile;
        } else {
            QMessageBox::warning(nullptr, QApplication::translate("main", "Robot profile"),
                                 QApplication::translate("main", "%1\nUsing the built-in thesis prototype instead.")
                                     .arg(QString::fromStdString(formatErrors(load.errors))));
            services_.profilePath.clear();
        }
    }

    session_ = std::make_unique<device::RobotSession>(services_.profile);
    streamer_ = std::make_unique<device::JobStreamer>(session_.get());
    sketch_ = std::make_unique<SketchModel>();
    services_.session = session_.get();
    services_.streamer = streamer_.get();
    services_.sketch = sketch_.get();

    window_ = std::make_unique<MainWindow>(services_);
    // The connected robot's own geometry, offered when it differs from the loaded profile.
    auto* offer = new RobotProfileOffer(session_.get(), window_.get(),
                                        QStandardPaths::writableLocation(QStandardPaths::AppDataLocation) +
                                            QStringLiteral("/robot-profile.json"));
    QObject::connect(offer, &RobotProfileOffer::used, window_.get(),
                     [w = window_.get()](const QString& m) { w->statusBar()->showMessage(m, 20000); });
    window_->connectionPanel()->setSimulationSpeed(simSpeed);
    addDefaultDocks(*window_);
    window_->restoreLayout();
}

Studio::~Studio() = default;

void Studio::openAtStart(const QStringList& files) {
    const QString example = exampleSketchPath();
    if (!files.isEmpty()) {
        const QString f = files.front();
        if (f.endsWith(QLatin1String(".gcode")) || f.endsWith(QLatin1String(".nc")) || f.endsWith(QLatin1String(".g")))
            window_->openGcodeFile(f);
        else
            window_->openSketchFile(f);
    } else if (!example.isEmpty()) {
        window_->openSketchFile(example, true);
    }
}

void Studio::connectAtStart(const QString& port, bool noConnect) {
    ConnectionPanel* connection = window_->connectionPanel();
    if (!port.isEmpty())
        connection->selectPort(port);
    const bool autoConnect =
        !noConnect && (!port.isEmpty() || firstStart_ || connection->selectedPort() == device::kSimulatedPortId);
    if (autoConnect)
        QTimer::singleShot(0, connection, &ConnectionPanel::toggleConnection);
}

} // namespace delta::ui
