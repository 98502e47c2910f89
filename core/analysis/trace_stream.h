// The firmware's trace stream (M1109, Cap:TRACE; docs/protocol.md): one sample line read, and the sequence
// numbers unwrapped into sample indices with the lost samples counted. Plain C++, no Qt.
//
// A sample line is "TR<ss> <A> <B> <C> <dA> <dB> <dC>": ss the sample's sequence number mod 256 as two
// upper-case hex digits (from 00), A B C the measured encoder counts, dX the set point less the measured
// count. Sample k was taken k × P ms after the trace started (P from the firmware's "echo:M1109 P<ms>").
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace delta {

struct TraceLine {
    int seq = 0;                               // 0..255
    std::array<std::int32_t, 3> counts{};      // measured, A B C
    std::array<std::int32_t, 3> errorCounts{}; // set point − measured, A B C
    std::array<std::int32_t, 3> setpoints() const {
        return {counts[0] + errorCounts[0], counts[1] + errorCounts[1], counts[2] + errorCounts[2]};
    }
};

// Whether `line` starts with the trace prefix (it is meant as a sample line, well formed or not).
bool isTraceLine(std::string_view line);
// Reads one sample line; nullopt (and why in `why`) when it is not exactly the format above
// (trailing '\r' and spaces are allowed).
std::optional<TraceLine> parseTraceLine(std::string_view line, std::string* why = nullptr);

// Unwraps sequence numbers: each sample's index k is the first k ≡ ss (mod 256) after the last
// sample's (the first sample's k is ss itself: the trace numbers from 00). Every index skipped is a
// lost sample. What the numbers cannot show: 256 or more samples lost in a row look like 256 fewer
// (a gap of 256 × m + d reads as d; at the firmware's 200 Hz that is 1.28 s of silence); a sample
// whose number repeats the previous one is taken as 256 later (255 lost), never as a duplicate.
class TraceSequence {
public:
    std::uint64_t take(int seq);
    std::uint64_t received() const { return received_; }
    std::uint64_t lost() const { return lost_; }
    // Gaps seen (runs of lost samples), and the largest.
    std::uint64_t gaps() const { return gaps_; }
    std::uint64_t largestGap() const { return largestGap_; }
    // The last index taken (nullopt before any).
    std::optional<std::uint64_t> last() const { return last_; }

private:
    std::optional<std::uint64_t> last_;
    std::uint64_t received_ = 0, lost_ = 0, gaps_ = 0, largestGap_ = 0;
};

} // namespace delta
