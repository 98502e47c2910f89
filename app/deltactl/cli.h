// deltactl's command registry and the argument helpers every command group shares (options, numbers, profile, output).
#pragma once

#include "core/profile/robot_profile.h"

#include <QJsonObject>
#include <QString>
#include <QStringList>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace delta::cli {

// Exit codes shared by all commands.
enum Exit : int {
    kOk = 0,
    kFailed = 1,      // the command ran and failed (bad profile file, device error ...)
    kUsage = 2,       // bad arguments
    kUnreachable = 3, // the pose or position is outside the workspace
};

struct Command {
    QString name;                                    // "ik"
    QString group;                                   // "Kinematics"
    QString usage;                                   // "ik X Y Z [--profile FILE] [--json]"
    QString summary;                                 // one line for `deltactl --help`
    QString help;                                    // the rest of `deltactl ik --help`
    std::function<int(const QStringList& args)> run; // args after the command name
};

class Registry {
public:
    void add(Command c) { commands_.push_back(std::move(c)); }
    const Command* find(const QString& name) const;
    const std::vector<Command>& commands() const { return commands_; }

private:
    std::vector<Command> commands_;
};

// The command groups; each lives in app/deltactl/<group>_commands.cpp.
void registerKinematicsCommands(Registry& registry);
void registerAnalysisCommands(Registry& registry); // contour_command.cpp

// Parsed command line of one command: --options (with or without a value) and positionals.
// A leading '-' followed by a digit or '.' is a (negative) number, not an option.
class Args {
public:
    // valueOptions take the next argument ("--profile FILE" or "--profile=FILE"); flags do not.
    Args(QString command, const QStringList& args, const QStringList& valueOptions, const QStringList& flags);

    bool ok() const { return error_.isEmpty(); }
    // ok(), printing the error when not: `if (!args.parsed()) return kUsage;`
    bool parsed() const;
    const QString& error() const { return error_; } // "deltactl ik: unknown option '--foo'"
    bool flag(const QString& name) const { return flags_.contains(name); }
    std::optional<QString> value(const QString& name) const;
    const QStringList& positionals() const { return positionals_; }
    const QString& command() const { return command_; }

    // The positional at index as a finite number; on failure prints
    // "deltactl ik: 'abc' is not a number (argument Y)" and returns nullopt.
    std::optional<double> number(int index, const QString& argName) const;
    // A --option's value as a number, same message with "(option --z)".
    std::optional<double> numberOption(const QString& name) const;
    // Requires exactly n positionals; prints "deltactl ik: expected X Y Z, got 2 arguments".
    bool expectPositionals(int n, const QString& names) const;

private:
    QString command_;
    QStringList positionals_;
    QStringList flags_;
    QList<QPair<QString, QString>> values_;
    QString error_;
};

// Loads --profile FILE or the default profile; prints every error and returns nullopt on failure.
struct LoadedProfile {
    RobotProfile profile;
    std::string path;
};
std::optional<LoadedProfile> loadProfile(const Args& args);

// Printing: stdout for results, stderr for errors ("deltactl <command>: message").
void out(const QString& text);
void err(const QString& text);
void printJson(const QJsonObject& object);
QString num(double v, int decimals = 3); // fixed decimals, no "-0"

} // namespace delta::cli
