// The trace stream's sample line and its sequence numbers (trace_stream.h).
#include "core/analysis/trace_stream.h"

#include "core/portable/protocol.h"

#include <charconv>
#include <cstring>

namespace delta {

namespace {

int hexDigit(char c) {
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

std::optional<TraceLine> refuse(std::string* why, std::string text) {
    if (why)
        *why = std::move(text);
    return std::nullopt;
}

} // namespace

bool isTraceLine(std::string_view line) {
    return line.starts_with(portable::protocol::kTracePrefix);
}

std::optional<TraceLine> parseTraceLine(std::string_view line, std::string* why) {
    if (!isTraceLine(line))
        return refuse(why, "not a trace line");
    while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
        line.remove_suffix(1);
    std::string_view rest = line.substr(std::strlen(portable::protocol::kTracePrefix));
    if (rest.size() < 2 || hexDigit(rest[0]) < 0 || hexDigit(rest[1]) < 0)
        return refuse(why, "the sequence number is not two upper-case hex digits");
    TraceLine t;
    t.seq = hexDigit(rest[0]) * 16 + hexDigit(rest[1]);
    rest.remove_prefix(2);
    static const char* const kNames[6] = {"A", "B", "C", "dA", "dB", "dC"};
    for (int i = 0; i < 6; ++i) {
        if (rest.empty() || rest.front() != ' ')
            return refuse(why, std::string("field ") + kNames[i] + ": missing");
        rest.remove_prefix(1);
        std::int32_t v = 0;
        const auto [end, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), v);
        if (ec != std::errc() || end == rest.data() || (end != rest.data() + rest.size() && *end != ' '))
            return refuse(why, std::string("field ") + kNames[i] + ": not a whole number of counts");
        rest.remove_prefix(std::size_t(end - rest.data()));
        (i < 3 ? t.counts[std::size_t(i)] : t.errorCounts[std::size_t(i - 3)]) = v;
    }
    if (!rest.empty())
        return refuse(why, "more than six numbers");
    return t;
}

std::uint64_t TraceSequence::take(int seq) {
    std::uint64_t k = 0;
    if (!last_) {
        k = std::uint64_t(seq & 0xFF);
    } else {
        std::uint64_t step = (std::uint64_t(seq & 0xFF) - (*last_ & 0xFF)) & 0xFF;
        if (step == 0)
            step = 256;
        k = *last_ + step;
    }
    const std::uint64_t gap = last_ ? k - *last_ - 1 : k;
    if (gap > 0) {
        lost_ += gap;
        ++gaps_;
        largestGap_ = std::max(largestGap_, gap);
    }
    last_ = k;
    ++received_;
    return k;
}

} // namespace delta
