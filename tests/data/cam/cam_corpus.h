// The CAM corpus (tests/data/cam): five files in the styles people have, each with the job options it runs with.
// <name>.canonical beside each is what core/program/cam_lines.h makes of it (arcs still G2/G3, events as "@M0:...").
#pragma once

namespace cam_corpus {

// Where each job starts: the robot jogged over the middle of the paper (a run starts from the robot's position).
inline constexpr double kStartZMm = 250;

struct File {
    const char* name;
    const char* tool;    // ToolMapping::parse spec
    double paperZMm;     // the paper height (robot Z of the file's Z 0); 0: none given
    const char* ignored; // the check's report of what means nothing here
    const char* mapped;  // ... and of the tool mapping
};

inline constexpr File kFiles[] = {
    {"linuxcnc_dxf2gcode.ngc", "none", 240,
     "ignored: 1\u00d7 G64 G17 G40 G49, 1\u00d7 T1 M6, 1\u00d7 S6000, 1\u00d7 M3 M8, 1\u00d7 M9 M5", ""},
    {"grbl_laser.nc", "laser-pen:z,down=0,up=3,plunge=300", 240, "ignored: 1\u00d7 G17 G40",
     "mapped: 3\u00d7 G1/G2/G3 with the laser on \u2192 G1 Z240 F300, 2\u00d7 G0 (travel) \u2192 G0 Z243, 1\u00d7 G1 "
     "with S0 "
     "\u2192 G0 Z243"},
    {"servo_plotter.gcode", "servo-pen,down=90,up=30", 0, "",
     "mapped: 3\u00d7 M5 \u2192 M280 P0 S30, 1\u00d7 M3 S90 \u2192 M280 P0 S90, 1\u00d7 M3 S75 \u2192 M280 P0 S75"},
    {"numbered_lowercase.gcode", "none", 0, "", ""},
    {"pause_message.gcode", "none", 0, "", ""},
};

} // namespace cam_corpus
