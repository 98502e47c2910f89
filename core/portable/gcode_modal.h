// The RS-274 subset CAM, laser and plotter tools write, as this robot takes it: each code's modal group, its place in
// the order of execution, and what it means here (sent to the firmware, done by the host, ignored or refused).
//
// Header-only, C++14, no heap. The firmware takes one command per line (command_rules.h); the host's normaliser
// (core/program/cam_lines.h) turns a source line of several words into those canonical lines by this table, in the
// RS-274 order of execution, and the job check then applies command_rules.h to each. Codes marked Ignored mean
// nothing to this robot: the host does not send them (the firmware does not know them, and need not: no flash or RAM
// on the Mega for no-ops) and the check lists them. A G or M code not in this table is a device command
// (command_rules.h), sent as written when it is alone on its line. docs/gcode.md shows this table.
#pragma once

#include <stdint.h>

namespace delta {
namespace portable {
namespace cam {

// Modal groups (RS-274/NGC 3 §3.4; Marlin's M117 and the device commands beside them).
enum class Group : uint8_t {
    NonModal,    // G4, G28, G53, G92, G92.1
    Motion,      // G0..G3, G80
    Plane,       // G17..G19
    Distance,    // G90, G91
    ArcDistance, // G90.1, G91.1
    FeedMode,    // G93..G95
    Units,       // G20, G21
    CutterComp,  // G40..G42
    LengthComp,  // G43, G49
    WorkOffset,  // G54..G59
    PathMode,    // G61, G61.1, G64
    Retract,     // G98, G99
    Stop,        // M0, M1, M2, M30
    ToolChange,  // M6 (and the T word)
    Spindle,     // M3, M4, M5
    Coolant,     // M7, M8, M9 (M7 and M8 may share a line)
    Override,    // M48, M49
    LineNumber,  // M110
};

enum class Handling : uint8_t {
    Sent,    // the firmware runs it (a canonical line of its own)
    Host,    // the host does it: the offsets, the modal motion, the tool mapping, pauses and the end
    Ignored, // means nothing here: not sent, counted in the check's report
    Refused, // cannot be done as the file means it: the check refuses the line
};

struct Code {
    char letter;    // 'G' or 'M'
    int16_t tenths; // the number times ten: G61.1 is 611
    Group group;
    Handling handling;
    uint8_t order; // the step in RS-274's order of execution (§3.8): lower runs first
    const char* meaning;
};

// Steps of the order of execution (RS-274/NGC 3 §3.8, table 8).
namespace order {
constexpr uint8_t kFeedMode = 2, kSpindleSpeed = 4, kToolChange = 6, kSpindle = 7, kCoolant = 8, kOverride = 9,
                  kDwell = 10, kPlane = 11, kUnits = 12, kCutterComp = 13, kLengthComp = 14, kWorkOffset = 15,
                  kPathMode = 16, kDistance = 17, kRetract = 18, kHomeOrOffset = 19, kMotion = 20, kStop = 21;
}

constexpr Code kCodes[] = {
    {'G', 0, Group::Motion, Handling::Sent, order::kMotion, "rapid move (G0 X Y Z)"},
    {'G', 10, Group::Motion, Handling::Sent, order::kMotion, "linear move (G1 X Y Z F)"},
    {'G', 20, Group::Motion, Handling::Host, order::kMotion, "clockwise arc (I J or R): sent as G1 chords"},
    {'G', 30, Group::Motion, Handling::Host, order::kMotion, "counter-clockwise arc (I J or R): sent as G1 chords"},
    {'G', 40, Group::NonModal, Handling::Sent, order::kDwell, "dwell (P ms or S s)"},
    {'G', 170, Group::Plane, Handling::Ignored, order::kPlane, "XY plane: the only plane here"},
    {'G', 180, Group::Plane, Handling::Refused, order::kPlane, "XZ plane: arcs in the XY plane (G17) only"},
    {'G', 190, Group::Plane, Handling::Refused, order::kPlane, "YZ plane: arcs in the XY plane (G17) only"},
    {'G', 200, Group::Units, Handling::Refused, order::kUnits, "inches: the firmware works in millimetres only (G21)"},
    {'G', 210, Group::Units, Handling::Sent, order::kUnits, "millimetres (the only unit)"},
    {'G', 280, Group::NonModal, Handling::Sent, order::kHomeOrOffset, "home (all columns; clears G92)"},
    {'G', 400, Group::CutterComp, Handling::Ignored, order::kCutterComp, "cutter compensation off: never on here"},
    {'G', 410, Group::CutterComp, Handling::Refused, order::kCutterComp, "cutter compensation: not done here"},
    {'G', 420, Group::CutterComp, Handling::Refused, order::kCutterComp, "cutter compensation: not done here"},
    {'G', 430, Group::LengthComp, Handling::Refused, order::kLengthComp, "tool length offset: not done here"},
    {'G', 490, Group::LengthComp, Handling::Ignored, order::kLengthComp, "tool length offset off: never on here"},
    {'G', 530, Group::NonModal, Handling::Host, order::kHomeOrOffset, "this line's move in robot coordinates"},
    {'G', 540, Group::WorkOffset, Handling::Host, order::kWorkOffset, "work offset 1 (the paper height)"},
    {'G', 550, Group::WorkOffset, Handling::Host, order::kWorkOffset, "work offset 2 (when set for the job)"},
    {'G', 560, Group::WorkOffset, Handling::Host, order::kWorkOffset, "work offset 3 (when set for the job)"},
    {'G', 570, Group::WorkOffset, Handling::Host, order::kWorkOffset, "work offset 4 (when set for the job)"},
    {'G', 580, Group::WorkOffset, Handling::Host, order::kWorkOffset, "work offset 5 (when set for the job)"},
    {'G', 590, Group::WorkOffset, Handling::Host, order::kWorkOffset, "work offset 6 (when set for the job)"},
    {'G', 610, Group::PathMode, Handling::Ignored, order::kPathMode, "exact path: the planner's junctions decide"},
    {'G', 611, Group::PathMode, Handling::Ignored, order::kPathMode, "exact stop: the planner's junctions decide"},
    {'G', 640, Group::PathMode, Handling::Ignored, order::kPathMode, "blending (P Q): the planner's junctions decide"},
    {'G', 800, Group::Motion, Handling::Ignored, order::kMotion, "canned cycle off: never on here"},
    {'G', 900, Group::Distance, Handling::Sent, order::kDistance, "absolute coordinates"},
    {'G', 901, Group::ArcDistance, Handling::Refused, order::kDistance, "absolute arc centres: I J are relative here"},
    {'G', 910, Group::Distance, Handling::Sent, order::kDistance, "relative coordinates"},
    {'G', 911, Group::ArcDistance, Handling::Ignored, order::kDistance, "relative arc centres: as here"},
    {'G', 920, Group::NonModal, Handling::Host, order::kHomeOrOffset, "set the position (G92 offset)"},
    {'G', 921, Group::NonModal, Handling::Host, order::kHomeOrOffset, "clear the G92 offset"},
    {'G', 930, Group::FeedMode, Handling::Refused, order::kFeedMode, "inverse time feed: feeds in mm/min only"},
    {'G', 940, Group::FeedMode, Handling::Ignored, order::kFeedMode, "feed per minute: as here"},
    {'G', 950, Group::FeedMode, Handling::Refused, order::kFeedMode, "feed per revolution: feeds in mm/min only"},
    {'G', 980, Group::Retract, Handling::Ignored, order::kRetract, "canned cycle retract: no cycles here"},
    {'G', 990, Group::Retract, Handling::Ignored, order::kRetract, "canned cycle retract: no cycles here"},
    {'M', 0, Group::Stop, Handling::Host, order::kStop, "pause until the user resumes (feed hold)"},
    {'M', 10, Group::Stop, Handling::Host, order::kStop, "optional pause: paused as M0"},
    {'M', 20, Group::Stop, Handling::Host, order::kStop, "program end: nothing after it is sent"},
    {'M', 30, Group::Spindle, Handling::Host, order::kSpindle, "spindle/laser/pen on: the tool mapping"},
    {'M', 40, Group::Spindle, Handling::Host, order::kSpindle, "spindle/laser/pen on (ccw): the tool mapping"},
    {'M', 50, Group::Spindle, Handling::Host, order::kSpindle, "spindle/laser/pen off: the tool mapping"},
    {'M', 60, Group::ToolChange, Handling::Ignored, order::kToolChange, "tool change: one tool here"},
    {'M', 70, Group::Coolant, Handling::Ignored, order::kCoolant, "mist coolant: none here"},
    {'M', 80, Group::Coolant, Handling::Ignored, order::kCoolant, "flood coolant: none here"},
    {'M', 90, Group::Coolant, Handling::Ignored, order::kCoolant, "coolant off: none here"},
    {'M', 300, Group::Stop, Handling::Host, order::kStop, "program end: nothing after it is sent"},
    {'M', 480, Group::Override, Handling::Ignored, order::kOverride, "overrides on: the robot's own"},
    {'M', 490, Group::Override, Handling::Ignored, order::kOverride, "overrides off: the robot's own"},
    {'M', 1100, Group::LineNumber, Handling::Ignored, order::kStop, "line numbers: the sender numbers the wire"},
};

// The code letter+tenths in the table, or nullptr (a device command: command_rules.h).
inline const Code* findCode(char letter, int32_t tenths) {
    for (const Code& c : kCodes)
        if (c.letter == letter && c.tenths == tenths)
            return &c;
    return nullptr;
}

// Modal groups whose codes may appear together on one line (M7 with M8).
inline bool mayShareLine(const Code& a, const Code& b) {
    return a.group == Group::Coolant && b.group == Group::Coolant && a.tenths != 90 && b.tenths != 90;
}

// The host's message for G20: the same text wherever inches are refused.
constexpr const char* kInchesRefused = "G20 (inches): the firmware works in millimetres only (G21)";

} // namespace cam
} // namespace portable
} // namespace delta
