// deltactl: the command-line tool; a dispatcher over the command groups in app/deltactl/ (kinematics; device later).
#include "app/deltactl/cli.h"

#include <QCoreApplication>

using namespace delta::cli;

#ifdef DELTACTL_DEVICE_COMMANDS
namespace delta::cli {
void registerDeviceCommands(Registry& registry);      // app/deltactl/device_commands.cpp
void registerRobotProfileCommand(Registry& registry); // app/deltactl/robot_profile_command.cpp
} // namespace delta::cli
#endif
#ifdef DELTACTL_CALIBRATION_COMMANDS
namespace delta::cli {
void registerCalibrationCommands(Registry& registry); // app/deltactl/calibration_commands.cpp
}
#endif

namespace {

void printHelp(const Registry& registry) {
    out("Usage: deltactl <command> [arguments] [options]\n"
        "DeltaStudio's command-line tool for the three-column linear delta robot.\n"
        "Every command takes --profile FILE (default: the thesis prototype) and --json.");
    QString group;
    for (const Command& c : registry.commands()) {
        if (c.group != group) {
            group = c.group;
            out("\n" + group + ":");
        }
        out(QString("  %1\n      %2").arg(c.usage, c.summary));
    }
    out("\nExit codes: 0 done, 1 failed, 2 bad arguments, 3 outside the workspace; device commands also\n"
        "4 no connection, 5 refused by the robot, 6 link lost, 128 + the signal when run is interrupted\n"
        "(130 for Ctrl-C; docs/device.md); calibrate also 7 fit refused (docs/calibration.md).\n"
        "'deltactl <command> --help' describes one command.");
}

} // namespace

int main(int argc, char** argv) {
    QCoreApplication app(argc, argv);
    QCoreApplication::setApplicationName("deltactl");
    Registry registry;
    registerKinematicsCommands(registry);
    registerAnalysisCommands(registry);
#ifdef DELTACTL_DEVICE_COMMANDS
    registerDeviceCommands(registry);
    registerRobotProfileCommand(registry);
#endif
#ifdef DELTACTL_CALIBRATION_COMMANDS
    registerCalibrationCommands(registry);
#endif

    QStringList args = QCoreApplication::arguments().mid(1);
    if (args.isEmpty()) {
        printHelp(registry);
        return kUsage;
    }
    const QString name = args.takeFirst();
    if (name == "--help" || name == "-h" || name == "help") {
        if (!args.isEmpty()) {
            if (const Command* c = registry.find(args.first())) {
                out("Usage: deltactl " + c->usage + "\n" + c->help);
                return kOk;
            }
        }
        printHelp(registry);
        return kOk;
    }
    const Command* command = registry.find(name);
    if (!command) {
        err(QString("deltactl: unknown command '%1' (see deltactl --help)").arg(name));
        return kUsage;
    }
    if (args.contains("--help") || args.contains("-h")) {
        out("Usage: deltactl " + command->usage + "\n" + command->help);
        return kOk;
    }
    return command->run(args);
}
