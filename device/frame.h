// Wire framing of docs/protocol.md: Marlin checksums, CRC-16 framing, and the parse of one firmware reply line.
//
// Pure functions on bytes (no Qt, no state) so that the framing is tested on its own.
#pragma once

#include "core/portable/protocol.h"
#include "core/program/command_text.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace delta::device {

// Lines the host sends are at most this long, framing and '\n' included (docs/protocol.md, Link): the
// firmware's limit without the '\n' (portable::protocol::kMaxLineBytes), so the host stays a byte under it.
inline constexpr std::size_t kMaxWireLineBytes = std::size_t(portable::protocol::kMaxLineBytes);
// The longest command text that still fits: "N<8 digits> " + text + "^XXXX\n" (or "*255\n").
inline constexpr std::size_t kMaxCommandBytes = kMaxWireLineBytes - 16;

// Marlin's checksum: XOR of every byte before '*'.
std::uint8_t xorChecksum(std::string_view bytes);
// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0).
std::uint16_t crc16(std::string_view bytes);

// "N<n> <command>*<checksum>\n"
std::string framePlain(long lineNumber, std::string_view command);
// "N<n> <command>^<CRC as 4 upper-case hex digits>\n"
std::string frameCrc(long lineNumber, std::string_view command);

// A firmware line with a "^XXXX" suffix: Valid (text without it), Invalid (suffix present, CRC
// wrong, or malformed), or None (no suffix: text is the whole line).
enum class CrcCheck { None, Valid, Invalid };
CrcCheck checkReplyCrc(std::string_view line, std::string_view& text);
// Appends "^XXXX" to a firmware line (used by tests and the fault proxy).
std::string withReplyCrc(std::string_view text);

// A G-code line as it is sent: comment (';' to the end, and '(...)') removed, whitespace trimmed
// (core/program/command_text.h).
using delta::cleanCommand;

// One line from the firmware, classified.
struct Reply {
    enum class Kind {
        Ok,     // "ok" [N<n> P<planner free> B<buffer free>]
        Resend, // "Resend: <n>" (or Marlin's "rs <n>")
        Busy,   // "echo:busy: ..."
        Error,  // "Error:<text>" (a refused line or a framing error)
        Alarm,  // "Error:ALARM:<code> <text>"
        Action, // "//action:<name> <args>"
        Start,  // "start": the firmware (re)started
        Text,   // anything else: echo:, reports (M114, M119, CAP:), FIRMWARE_NAME, Cap:
    };
    Kind kind = Kind::Text;
    long number = -1;     // Ok: N (-1 when absent); Resend: the line asked for
    int plannerFree = -1; // Ok: P (-1 when absent)
    int bufferFree = -1;  // Ok: B (-1 when absent)
    std::string text;     // Error: the text after "Error:"; Alarm: the text; Action: args; Text: the line
    std::string code;     // Alarm: the code (LIMIT, ESTOP, ...); Action: the name
};

Reply parseReply(std::string_view line);

// True when every byte is printable ASCII or tab (a line read at the wrong baud rate is not).
bool isPrintableText(std::string_view line);
// The bytes with every one that is not printable ASCII or tab written as \xNN (and '\' as "\\"),
// for showing a line that carries such bytes.
std::string escapeText(std::string_view bytes);

} // namespace delta::device
