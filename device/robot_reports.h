// The robot's reports as plain values (position, switches) and what a command the session sent was for: shared by
// RobotSession and the firmware dialects that read the reports (device/dialect.h).
#pragma once

#include <QtGlobal>

#include <array>

namespace delta::device {

// What a command the session sent was for: commandFailed names it, so that a listener picks its own
// failures without matching G-code text.
enum class RobotOperation {
    Query,         // the session's own reads (position, switches, the motion limits)
    Home,          // G28 and the position read after it
    Jog,           // a relative or continuous jog, its cancel
    RunnerJog,     // M1104
    Move,          // a straight move to a point
    Gripper,       // M280
    ReadGains,     // M301 C<n>
    SetGains,      // M301 C<n> P I D F
    StepCapture,   // M1101
    Autotune,      // M303
    ReadSettings,  // M503
    StoreSettings, // M500
    LoadSettings,  // M501
    ResetSettings, // M502
    Geometry,      // M665
    ClearAlarm,    // M999
    JobLineCount,  // M1108
    Console,       // a line typed in a console (sendRaw)
    Job,           // a line of a job (sendTracked, JobStreamer)
};

struct RobotPosition {
    // Logical position (after G92); meaningful only when cartesianKnown: a robot that is not homed
    // reports its Cartesian position as unknown ("X:? Y:? Z:?"), never as 0.
    double xMm = 0, yMm = 0, zMm = 0;
    bool cartesianKnown = false;
    std::array<qint32, 3> counts{0, 0, 0}; // encoder counts A, B, C (known before homing too)
};

struct SwitchStates {
    std::array<bool, 3> triggered{false, false, false}; // A, B, C; true = pressed (or a broken wire)
    bool known = false;                                 // false until the firmware has reported them (M119)
};

} // namespace delta::device
