// Number formatting shared by the profile and kinematics messages ("231 mm", "75°").
#pragma once

#include "core/base/number_format.h"

#include <string>

namespace delta::text {

// A value rounded to one decimal, without a trailing ".0" ("231", "155.9", "-3").
inline std::string num(double v) {
    return formatNumber(v, 1);
}

inline std::string mm(double v) {
    return num(v) + " mm";
}
inline std::string deg(double rad) {
    return num(rad * 180.0 / 3.141592653589793) + "°";
}

} // namespace delta::text
