// deltastudio: the DeltaStudio window. Composition only: the command line, then the studio
// (ui/studio/studio.h) opened on the given file and connected as asked.
#include "ui/studio/studio.h"

#include <QApplication>
#include <QCommandLineParser>

using namespace delta;

int main(int argc, char** argv) {
    QApplication app(argc, argv);
    ui::setUpStudioApplication(QStringLiteral(DELTA_VERSION));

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
    const QCommandLineOption simSpeedOpt(
        QStringLiteral("sim-speed"),
        QApplication::translate("main", "Simulated seconds per second for the simulated robot."),
        QStringLiteral("factor"), QStringLiteral("1"));
    cli.addOptions({profileOpt, portOpt, noConnectOpt, simSpeedOpt});
    cli.addPositionalArgument(QStringLiteral("file"),
                              QApplication::translate("main", "A sketch or G-code file to open."));
    cli.process(app);

    ui::Studio studio(cli.value(profileOpt), cli.value(simSpeedOpt).toDouble());
    studio.openAtStart(cli.positionalArguments());
    studio.window().show();
    studio.connectAtStart(cli.value(portOpt), cli.isSet(noConnectOpt));
    return QApplication::exec();
}
