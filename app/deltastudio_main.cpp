// deltastudio: the DeltaStudio window. Composition only: profile, session, job streamer, sketch,
// window.
#include "app/studio/docks.h"
#include "core/profile/robot_profile.h"
#include "device/job_streamer.h"
#include "device/port_discovery.h"
#include "device/robot_session.h"
#include "ui/connection/connection_panel.h"
#include "ui/mainwindow/main_window.h"
#include "ui/mainwindow/screenshot_tour.h"
#include "ui/sketch/sketch_document.h"
#include "ui/sketch/sketch_model.h"

#include <QApplication>
#include <QCommandLineParser>
#include <QDir>
#include <QLibraryInfo>
#include <QLocale>
#include <QMessageBox>
#include <QSettings>
#include <QTimer>
#include <QTranslator>

using namespace delta;

int main(int argc, char** argv) {
    QApplication app(argc, argv);
    QApplication::setOrganizationName(QStringLiteral("DeltaStudio"));
    QApplication::setApplicationName(QStringLiteral("DeltaStudio"));
    QApplication::setApplicationVersion(QStringLiteral(DELTA_VERSION));
    QApplication::setWindowIcon(QIcon(QStringLiteral(":/deltastudio/icons/deltastudio.svg")));
    QApplication::setDesktopFileName(QStringLiteral("deltastudio"));

    QTranslator qtTranslator, appTranslator;
    if (qtTranslator.load(QLocale(), QStringLiteral("qtbase"), QStringLiteral("_"),
                          QLibraryInfo::path(QLibraryInfo::TranslationsPath)))
        QApplication::installTranslator(&qtTranslator);
    if (appTranslator.load(QLocale(), QStringLiteral("deltastudio"), QStringLiteral("_"),
                           QApplication::applicationDirPath() + QStringLiteral("/../share/deltastudio/translations")))
        QApplication::installTranslator(&appTranslator);

    QCommandLineParser cli;
    cli.setApplicationDescription(QApplication::translate("main", "Sketch, jog and run jobs on a linear delta robot."));
    cli.addHelpOption();
    cli.addVersionOption();
    const QCommandLineOption profileOpt(
        QStringLiteral("profile"), QApplication::translate("main", "Robot profile (JSON)."), QStringLiteral("file"));
    const QCommandLineOption portOpt(
        QStringLiteral("port"),
        QApplication::translate("main", "Port to connect to at start (\"sim\": the simulated robot)."),
        QStringLiteral("id"));
    const QCommandLineOption noConnectOpt(QStringLiteral("no-connect"),
                                          QApplication::translate("main", "Do not connect at start."));
    const QCommandLineOption screenshotOpt(
        QStringLiteral("screenshots"),
        QApplication::translate("main", "Take the user guide's screenshots into a folder and quit."),
        QStringLiteral("dir"));
    const QCommandLineOption simSpeedOpt(
        QStringLiteral("sim-speed"),
        QApplication::translate("main", "Simulated seconds per second for the simulated robot."),
        QStringLiteral("factor"), QStringLiteral("1"));
    cli.addOptions({profileOpt, portOpt, noConnectOpt, screenshotOpt, simSpeedOpt});
    cli.addPositionalArgument(QStringLiteral("file"),
                              QApplication::translate("main", "A sketch or G-code file to open."));
    cli.process(app);

    QSettings settings;
    const bool firstStart = !settings.contains(QStringLiteral("robot/port"));
    ui::Services services;
    services.profilePath =
        cli.isSet(profileOpt) ? cli.value(profileOpt) : settings.value(QStringLiteral("robot/profile")).toString();
    if (services.profilePath.isEmpty())
        services.profilePath = QString::fromStdString(defaultProfilePath());
    if (!services.profilePath.isEmpty()) {
        const ProfileLoad load = loadProfileFile(services.profilePath.toStdString());
        if (load.profile) {
            services.profile = *load.profile;
        } else {
            QMessageBox::warning(nullptr, QApplication::translate("main", "Robot profile"),
                                 QApplication::translate("main", "%1\nUsing the built-in thesis prototype instead.")
                                     .arg(QString::fromStdString(formatErrors(load.errors))));
            services.profilePath.clear();
        }
    }

    device::RobotSession session(services.profile);
    device::JobStreamer streamer(&session);
    ui::SketchModel sketch;
    services.session = &session;
    services.streamer = &streamer;
    services.sketch = &sketch;

    ui::MainWindow window(services);
    window.connectionPanel()->setSimulationSpeed(cli.value(simSpeedOpt).toDouble());
    studio::addDefaultDocks(window);
    window.restoreLayout();

    // First start (or no file given): the drawing example, so Home → Run works at once.
    const QStringList files = cli.positionalArguments();
    const QString example = ui::exampleSketchPath();
    if (!files.isEmpty()) {
        const QString f = files.front();
        if (f.endsWith(QLatin1String(".gcode")) || f.endsWith(QLatin1String(".nc")) || f.endsWith(QLatin1String(".g")))
            window.openGcodeFile(f);
        else
            window.openSketchFile(f);
    } else if (!example.isEmpty()) {
        window.openSketchFile(example, true);
    }
    window.show();

    if (cli.isSet(screenshotOpt)) {
        auto* tour = new ui::ScreenshotTour(&window, cli.value(screenshotOpt), &app);
        QTimer::singleShot(0, tour, &ui::ScreenshotTour::start);
        return QApplication::exec();
    }
    if (cli.isSet(portOpt))
        window.connectionPanel()->selectPort(cli.value(portOpt));
    const bool autoConnect =
        !cli.isSet(noConnectOpt) &&
        (cli.isSet(portOpt) || firstStart || window.connectionPanel()->selectedPort() == device::kSimulatedPortId);
    if (autoConnect)
        QTimer::singleShot(0, window.connectionPanel(), &ui::ConnectionPanel::toggleConnection);
    return QApplication::exec();
}
