// Dialect: which firmware is on the other end (ours, or a stock Marlin 2.x delta), chosen from its M115
// FIRMWARE_NAME; what it can do (a capability table per dialect: a command it lacks is refused before
// anything is sent, naming the command); how its report lines read (position, endstops, refusals);
// and how its ok replies count lines. Marlin's report forms are in device/marlin_replies.h.
#pragma once

#include "device/robot_reports.h"

#include <QString>
#include <QStringList>

namespace delta::device {

struct FirmwareInfo;

enum class DialectKind {
    Unknown,     // nothing said what it is (or not connected): driving it would be a guess
    DeltaStudio, // our firmware (FIRMWARE_NAME:DeltaStudio ...)
    Marlin,      // stock Marlin 2.x built for a delta (FIRMWARE_NAME:Marlin ...)
};

class Dialect {
public:
    Dialect() = default; // Unknown
    explicit Dialect(DialectKind kind) : kind_(kind) {}
    // From the FIRMWARE_NAME value of M115 ("DeltaStudio 0.1.0 (board:host)", "Marlin bugfix-2.1.x (...)").
    static Dialect fromFirmwareName(const QString& firmwareName);
    static Dialect fromFirmware(const FirmwareInfo& info);

    DialectKind kind() const { return kind_; }
    bool known() const { return kind_ != DialectKind::Unknown; }
    // For the window and deltactl status: "DeltaStudio", "Marlin 2.x delta", "unknown".
    QString name() const;

    // What the firmware lacks for `op`, e.g. "this firmware has no single-runner jog (M1104)"; empty
    // when it has it (for our firmware, capability lines may still refuse it: FirmwareInfo).
    QString lacks(RobotOperation op) const;
    // The firmware says itself whether it is homed (ours: "X:? Y:? Z:?" while not). A Marlin prints a
    // position whether it knows it or not and may allow moves before homing: for us it is not homed
    // until we homed it in this session, its position unknown until then.
    bool reportsHomed() const { return kind_ == DialectKind::DeltaStudio; }
    // The firmware's ok N<n> names the line the ok is for (Marlin's ADVANCED_OK), not the last line its
    // framer took (ours, docs/protocol.md): see LineProtocol's custody and completion.
    bool okNamesItsOwnLine() const { return kind_ == DialectKind::Marlin; }
    // The ok replies carry P and B even without Cap:ADVANCED_OK (Marlin's M115 never prints it).
    bool advancedOkWithoutCap() const { return kind_ == DialectKind::Marlin; }

    // A position report (M114, G28's report, ours: also M154's): false when the line is no such report.
    bool parsePosition(const QString& line, RobotPosition& out) const;
    // The endstop report of M119 (its lines before the ok): false when no line of the three columns'
    // switches is in it (the states stay unknown).
    bool parseSwitches(const QStringList& lines, SwitchStates& out) const;
    // The firmware's refusal of a command it does not know, as its text ("Unknown command: \"M1104 C0 D5\""
    // from Marlin's echo: line); empty when the line is no such refusal. Any dialect: the line says it.
    static QString unknownCommandRefusal(const QString& line);
    // An Error: text that says the firmware stopped for good (Marlin's "Printer halted. kill() called!"
    // after M112 or a kill: it answers nothing until the board is reset): raised as the alarm kHaltedAlarm.
    static bool halts(const QString& errorText);
    static constexpr const char* kHaltedAlarm = "HALTED";

private:
    DialectKind kind_ = DialectKind::Unknown;
};

} // namespace delta::device
