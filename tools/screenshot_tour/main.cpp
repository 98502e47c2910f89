// deltastudio-screenshots: takes the user guide's screenshots (docs/images) of the studio as a
// first start shows it, on the simulated robot; tools/screenshots runs it under Xvfb.
#include "tools/screenshot_tour/screenshot_tour.h"
#include "ui/studio/studio.h"

#include <QApplication>
#include <QCommandLineParser>
#include <QTimer>

using namespace delta;

int main(int argc, char** argv) {
    QApplication app(argc, argv);
    ui::setUpStudioApplication(QStringLiteral(DELTA_VERSION));

    QCommandLineParser cli;
    cli.setApplicationDescription(QStringLiteral("Takes the user guide's screenshots into a folder and quits."));
    cli.addHelpOption();
    const QCommandLineOption simSpeedOpt(QStringLiteral("sim-speed"),
                                         QStringLiteral("Simulated seconds per second for the simulated robot."),
                                         QStringLiteral("factor"), QStringLiteral("1"));
    cli.addOption(simSpeedOpt);
    cli.addPositionalArgument(QStringLiteral("dir"), QStringLiteral("Where the PNG files go."));
    cli.process(app);
    if (cli.positionalArguments().size() != 1)
        cli.showHelp(2);

    ui::Studio studio(QString(), cli.value(simSpeedOpt).toDouble());
    studio.openAtStart({});
    studio.window().show();
    ui::ScreenshotTour tour(&studio.window(), cli.positionalArguments().front());
    QTimer::singleShot(0, &tour, &ui::ScreenshotTour::start);
    return QApplication::exec();
}
