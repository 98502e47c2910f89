// The pen or tool from a file: how spindle, laser and pen commands (M3/M4 with or without S, M5, G1 ... S power) map to
// this robot's pen, a servo angle on the gripper's servo (M280 P0 S) or a Z height, by one of the common conventions
// (the presets). Chosen for a job (JobCheckModel::cam), shown by describe(). Qt-free.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace delta {

struct ToolMapping {
    enum class Preset {
        None,       // M3/M4/M5 and S mean nothing here: ignored and listed (a Z-drawing CAM file)
        ServoPen,   // M3 S<angle>: the servo to that angle (M280 P0 S<angle>); M3 alone: down; M5: up
        SpindlePen, // M3/M4: pen down; M5: pen up
        LaserPen,   // M3/M4 arm, M5 disarms; G1/G2/G3 with S > 0 while armed draw (pen down), G0 and S0 lift
    };
    enum class Pen {
        Servo, // down/up are servo angles: M280 P0 S<deg>
        Z,     // down/up are heights in the work coordinates (Z 0: the paper height): G1 Z / G0 Z
    };
    Preset preset = Preset::None;
    Pen pen = Pen::Servo;
    double downDeg = 100, upDeg = 40; // Pen::Servo
    double downZMm = 0, upZMm = 5;    // Pen::Z, work coordinates
    double plungeMmPerMin = 600;      // Pen::Z: the feed of the move down

    // "none", "servo-pen", "spindle-pen", "laser-pen", optionally ":z" or ":servo" (the pen) and ",down=<v>",
    // ",up=<v>", ",plunge=<mm/min>" (degrees for a servo, mm for Z): "spindle-pen:z,down=-0.5,up=3". False with
    // `error` naming the part and why.
    static bool parse(std::string_view spec, ToolMapping& out, std::string& error);
    std::string name() const;     // the spec parse() reads back
    std::string describe() const; // "spindle-pen: M3/M4 → M280 P0 S100 (pen down), M5 → M280 P0 S40 (pen up)"
    bool operator==(const ToolMapping&) const = default;
};

const char* presetName(ToolMapping::Preset preset);

} // namespace delta
