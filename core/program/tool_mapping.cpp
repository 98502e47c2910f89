// The pen or tool from a file: the presets, read from and written to their spec.
#include "core/program/tool_mapping.h"

#include "core/base/number_format.h"

#include <charconv>
#include <cmath>

namespace delta {

const char* presetName(ToolMapping::Preset preset) {
    switch (preset) {
    case ToolMapping::Preset::None:
        return "none";
    case ToolMapping::Preset::ServoPen:
        return "servo-pen";
    case ToolMapping::Preset::SpindlePen:
        return "spindle-pen";
    case ToolMapping::Preset::LaserPen:
        return "laser-pen";
    }
    return "?";
}

namespace {

bool readValue(std::string_view text, double& out) {
    const char* b = text.data();
    const char* e = b + text.size();
    if (b != e && *b == '+')
        ++b;
    const auto r = std::from_chars(b, e, out, std::chars_format::fixed);
    return r.ec == std::errc() && r.ptr == e && std::isfinite(out);
}

// One ",key=value" option of a spec into `m`; the error names it.
bool readOption(std::string_view option, ToolMapping& m, std::string& error) {
    const std::size_t eq = option.find('=');
    const std::string_view key = option.substr(0, eq);
    double v = 0;
    if (eq == std::string_view::npos || !readValue(option.substr(eq + 1), v)) {
        error = "tool mapping: '" + std::string(option) + "': expected down=, up= or plunge= with a number";
        return false;
    }
    const bool servo = m.pen == ToolMapping::Pen::Servo;
    if ((key == "down" || key == "up") && servo && !(v >= 0 && v <= 180)) {
        error = "tool mapping: " + std::string(key) + ": a servo angle must be 0..180 degrees, got " + formatNumber(v);
        return false;
    }
    if (key == "down")
        (servo ? m.downDeg : m.downZMm) = v;
    else if (key == "up")
        (servo ? m.upDeg : m.upZMm) = v;
    else if (key == "plunge" && v > 0)
        m.plungeMmPerMin = v;
    else {
        error = key == "plunge" ? "tool mapping: plunge: must be a positive feed in mm/min"
                                : "tool mapping: unknown option '" + std::string(key) + "' (down, up, plunge)";
        return false;
    }
    return true;
}

} // namespace

bool ToolMapping::parse(std::string_view spec, ToolMapping& out, std::string& error) {
    ToolMapping m;
    const std::size_t comma = spec.find(',');
    std::string_view head = spec.substr(0, comma);
    std::string_view rest = comma == std::string_view::npos ? std::string_view() : spec.substr(comma + 1);
    if (const std::size_t colon = head.find(':'); colon != std::string_view::npos) {
        const std::string_view pen = head.substr(colon + 1);
        if (pen == "z")
            m.pen = Pen::Z;
        else if (pen != "servo") {
            error = "tool mapping: pen '" + std::string(pen) + "': expected servo or z";
            return false;
        }
        head = head.substr(0, colon);
    }
    bool known = false;
    for (Preset p : {Preset::None, Preset::ServoPen, Preset::SpindlePen, Preset::LaserPen})
        if (head == presetName(p)) {
            m.preset = p;
            known = true;
        }
    if (!known) {
        error = "tool mapping: unknown preset '" + std::string(head) + "' (none, servo-pen, spindle-pen, laser-pen)";
        return false;
    }
    if (m.preset == Preset::ServoPen && m.pen == Pen::Z) {
        error = "tool mapping: servo-pen takes the angle from M3 S: its pen is the servo";
        return false;
    }
    while (!rest.empty()) {
        const std::size_t next = rest.find(',');
        if (!readOption(rest.substr(0, next), m, error))
            return false;
        rest = next == std::string_view::npos ? std::string_view() : rest.substr(next + 1);
    }
    out = m;
    return true;
}

std::string ToolMapping::name() const {
    std::string s = presetName(preset);
    if (preset == Preset::None)
        return s;
    if (pen == Pen::Z)
        return s + ":z,down=" + formatNumber(downZMm) + ",up=" + formatNumber(upZMm) +
               ",plunge=" + formatNumber(plungeMmPerMin);
    return s + ",down=" + formatNumber(downDeg) + ",up=" + formatNumber(upDeg);
}

std::string ToolMapping::describe() const {
    const std::string down = pen == Pen::Z ? "G1 Z" + formatNumber(downZMm) + " F" + formatNumber(plungeMmPerMin)
                                           : "M280 P0 S" + formatNumber(downDeg);
    const std::string up = pen == Pen::Z ? "G0 Z" + formatNumber(upZMm) : "M280 P0 S" + formatNumber(upDeg);
    const std::string where = pen == Pen::Z ? " (Z in work coordinates)" : "";
    switch (preset) {
    case Preset::None:
        return "none: M3/M4/M5 and S ignored";
    case Preset::ServoPen:
        return "servo-pen: M3 S<angle> \u2192 M280 P0 S<angle>, M3 \u2192 " + down + ", M5 \u2192 " + up;
    case Preset::SpindlePen:
        return "spindle-pen: M3/M4 \u2192 " + down + " (pen down), M5 \u2192 " + up + " (pen up)" + where;
    case Preset::LaserPen:
        return "laser-pen: G1/G2/G3 with S > 0 after M3/M4 \u2192 " + down + " (pen down), G0, S0 or M5 \u2192 " + up +
               " (pen up)" + where;
    }
    return {};
}

} // namespace delta
