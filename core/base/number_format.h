// Shortest fixed-point text for a number (G-code words, messages): up to N decimals, no trailing zeros, no "-0".
#pragma once

#include <string>

namespace delta {

// formatNumber(12.5) == "12.5", formatNumber(-0.0001) == "0", formatNumber(3) == "3".
std::string formatNumber(double value, int decimals = 3);
// Appends the same text to `out` without a temporary string.
void appendNumber(std::string& out, double value, int decimals = 3);
// A duration as m:ss, or h:mm:ss from an hour on, rounded to the second; "–" when not a
// non-negative number.
std::string formatDuration(double seconds);

} // namespace delta
