// Dialect: the firmware's kind from M115, its capability table, and its report forms.
#include "device/dialect.h"

#include "device/line_protocol.h"
#include "device/marlin_replies.h"
#include "device/robot_session.h"

namespace delta::device {

Dialect Dialect::fromFirmwareName(const QString& firmwareName) {
    if (firmwareName.startsWith(QLatin1String("DeltaStudio")))
        return Dialect(DialectKind::DeltaStudio);
    if (firmwareName.startsWith(QLatin1String("Marlin")))
        return Dialect(DialectKind::Marlin);
    return {};
}

Dialect Dialect::fromFirmware(const FirmwareInfo& info) {
    return fromFirmwareName(info.firmwareName);
}

QString Dialect::name() const {
    switch (kind_) {
    case DialectKind::DeltaStudio:
        return QStringLiteral("DeltaStudio");
    case DialectKind::Marlin:
        return QStringLiteral("Marlin 2.x delta");
    case DialectKind::Unknown:
        break;
    }
    return QStringLiteral("unknown");
}

namespace {
// What a stock Marlin 2.x delta lacks, by operation (../shared/reference/marlin-2.1-delta-replies.txt:
// M1104, M280 and M301 answered "Unknown command"; M1101, M1108, the column autotune and the per-column
// M665 are DeltaStudio's own words, which Marlin gives other meanings or none).
struct Lack {
    RobotOperation op;
    const char* what;
};
constexpr Lack kMarlinLacks[] = {
    {RobotOperation::RunnerJog, "single-runner jog (M1104)"},
    {RobotOperation::Gripper, "servo gripper (M280: Unknown command in a build without servos)"},
    {RobotOperation::ReadGains, "column PID gains (M301 C<n>)"},
    {RobotOperation::SetGains, "column PID gains (M301 C<n>)"},
    {RobotOperation::StepCapture, "step-response capture (M1101)"},
    {RobotOperation::Autotune, "column relay autotune (M303 C<n>; Marlin's M303 tunes heaters)"},
    {RobotOperation::Geometry, "per-column geometry (M665 C<n>; a Marlin delta's M665 takes L R H and trims)"},
    {RobotOperation::JobLineCount, "job line count (M1108)"},
};
} // namespace

QString Dialect::lacks(RobotOperation op) const {
    if (kind_ != DialectKind::Marlin)
        return {};
    for (const Lack& l : kMarlinLacks)
        if (l.op == op)
            return QStringLiteral("this firmware has no %1").arg(QLatin1String(l.what));
    return {};
}

bool Dialect::parsePosition(const QString& line, RobotPosition& out) const {
    if (kind_ == DialectKind::Marlin)
        return marlin::parsePosition(line, out);
    return device::parsePosition(line, out);
}

bool Dialect::parseSwitches(const QStringList& lines, SwitchStates& out) const {
    SwitchStates s;
    std::array<bool, 3> seen{false, false, false};
    for (const QString& line : lines) {
        int column = -1;
        bool triggered = false;
        if (kind_ == DialectKind::Marlin) {
            if (!marlin::parseSwitchLine(line, column, triggered))
                continue;
        } else {
            // Ours: "A: open", "B: TRIGGERED".
            if (line.size() < 3 || line[1] != QLatin1Char(':') || line[0] < QLatin1Char('A') ||
                line[0] > QLatin1Char('C'))
                continue;
            column = line[0].unicode() - 'A';
            const QString state = line.mid(2).trimmed();
            if (state != QLatin1String("open") && state != QLatin1String("TRIGGERED"))
                continue;
            triggered = state == QLatin1String("TRIGGERED");
        }
        s.triggered[std::size_t(column)] = triggered;
        seen[std::size_t(column)] = true;
    }
    if (!(seen[0] && seen[1] && seen[2]))
        return false;
    s.known = true;
    out = s;
    return true;
}

QString Dialect::unknownCommandRefusal(const QString& line) {
    return marlin::unknownCommand(line);
}

bool Dialect::halts(const QString& errorText) {
    return marlin::isHalted(errorText);
}

} // namespace delta::device
