// Number formatting shared by the profile and kinematics messages ("231 mm", "75°").
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace delta::text {

// A value rounded to one decimal, without a trailing ".0" ("231", "155.9", "-3").
inline std::string num(double v) {
    if (std::isnan(v))
        return "nan";
    if (std::isinf(v))
        return v > 0 ? "inf" : "-inf";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f", v);
    std::string s(buf);
    if (s.size() > 2 && s.compare(s.size() - 2, 2, ".0") == 0)
        s.resize(s.size() - 2);
    if (s == "-0")
        s = "0";
    return s;
}

inline std::string mm(double v) { return num(v) + " mm"; }
inline std::string deg(double rad) { return num(rad * 180.0 / 3.141592653589793) + "°"; }

} // namespace delta::text
