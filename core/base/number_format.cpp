// Shortest fixed-point text for a number (std::to_chars with a fixed precision, then trimmed); durations as m:ss.
#include "core/base/number_format.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace delta {

void appendNumber(std::string& out, double value, int decimals) {
    if (!std::isfinite(value)) {
        out += std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
        return;
    }
    // Room for any finite double in fixed notation (up to 309 integer digits): G-code has no
    // exponent form ('E' is a word letter), so the exponent fallback below must never be taken
    // for a sane number of decimals.
    char buf[512];
    auto res = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::fixed, decimals);
    if (res.ec != std::errc()) {
        res = std::to_chars(buf, buf + sizeof buf, value);
        out.append(buf, static_cast<std::size_t>(res.ptr - buf));
        return;
    }
    char* end = res.ptr;
    char* dot = nullptr;
    for (char* p = buf; p < end; ++p)
        if (*p == '.')
            dot = p;
    if (dot) {
        while (end > dot + 1 && end[-1] == '0')
            --end;
        if (end == dot + 1)
            end = dot;
    }
    const char* begin = buf;
    if (end - begin == 2 && begin[0] == '-' && begin[1] == '0')
        ++begin;
    out.append(begin, static_cast<std::size_t>(end - begin));
}

std::string formatNumber(double value, int decimals) {
    std::string s;
    appendNumber(s, value, decimals);
    return s;
}

std::string formatDuration(double seconds) {
    if (!(seconds >= 0) || !std::isfinite(seconds))
        return "\u2013";
    const long long s = std::llround(seconds);
    char buf[48];
    if (s >= 3600)
        std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
    else
        std::snprintf(buf, sizeof buf, "%lld:%02lld", s / 60, s % 60);
    return buf;
}

} // namespace delta
