// Wire framing of docs/protocol.md: checksums, CRC framing, reply classification.
#include "device/frame.h"

#include "core/portable/crc16.h"

#include <cctype>
#include <charconv>
#include <cstdio>

namespace delta::device {

std::uint8_t xorChecksum(std::string_view bytes) {
    return portable::xorChecksum(bytes.data(), bytes.size());
}

std::uint16_t crc16(std::string_view bytes) {
    return portable::crc16Ccitt(bytes.data(), bytes.size());
}

namespace {
std::string numbered(long lineNumber, std::string_view command) {
    std::string s = "N" + std::to_string(lineNumber) + " ";
    s.append(command);
    return s;
}

std::string hex4(std::uint16_t v) {
    char buf[5];
    std::snprintf(buf, sizeof buf, "%04X", static_cast<unsigned>(v));
    return buf;
}

int hexDigit(char c) {
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
        s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
        s.remove_suffix(1);
    return s;
}

bool startsWith(std::string_view s, std::string_view prefix) {
    return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

// Parses the integer after a letter word, e.g. "N12" → 12. False when there is no number.
bool wordNumber(std::string_view word, long& out) {
    if (word.size() < 2)
        return false;
    const char* b = word.data() + 1;
    const char* e = word.data() + word.size();
    auto [p, ec] = std::from_chars(b, e, out);
    return ec == std::errc() && p == e;
}
} // namespace

std::string framePlain(long lineNumber, std::string_view command) {
    std::string s = numbered(lineNumber, command);
    s += '*';
    s += std::to_string(xorChecksum(std::string_view(s).substr(0, s.size() - 1)));
    s += '\n';
    return s;
}

std::string frameCrc(long lineNumber, std::string_view command) {
    std::string s = numbered(lineNumber, command);
    s += '^';
    s += hex4(crc16(std::string_view(s).substr(0, s.size() - 1)));
    s += '\n';
    return s;
}

CrcCheck checkReplyCrc(std::string_view line, std::string_view& text) {
    const std::size_t caret = line.rfind('^');
    if (caret == std::string_view::npos) {
        text = line;
        return CrcCheck::None;
    }
    const std::string_view digits = line.substr(caret + 1);
    if (digits.size() != 4) {
        text = line;
        return CrcCheck::Invalid;
    }
    unsigned v = 0;
    for (char c : digits) {
        const int d = hexDigit(c);
        if (d < 0) {
            text = line;
            return CrcCheck::Invalid;
        }
        v = v * 16 + static_cast<unsigned>(d);
    }
    const std::string_view body = line.substr(0, caret);
    if (crc16(body) != v) {
        text = line;
        return CrcCheck::Invalid;
    }
    text = body;
    return CrcCheck::Valid;
}

std::string withReplyCrc(std::string_view text) {
    std::string s(text);
    s += '^';
    s += hex4(crc16(text));
    return s;
}

std::string escapeText(std::string_view bytes) {
    std::string out;
    for (char c : bytes) {
        const auto u = static_cast<unsigned char>(c);
        if (u == '\\') {
            out += "\\\\";
        } else if (u == '\t' || (u >= 0x20 && u < 0x7F)) {
            out += c;
        } else {
            char buf[5];
            std::snprintf(buf, sizeof buf, "\\x%02X", unsigned(u));
            out += buf;
        }
    }
    return out;
}

bool isPrintableText(std::string_view line) {
    for (char c : line) {
        const auto u = static_cast<unsigned char>(c);
        if (!(u == '\t' || (u >= 0x20 && u < 0x7F)))
            return false;
    }
    return true;
}

namespace {

// The words of an ok after "ok": N, P and B (others ignored).
void takeOkWords(std::string_view rest, Reply& r) {
    while (!rest.empty()) {
        rest = trim(rest);
        const std::size_t sp = rest.find(' ');
        const std::string_view word = rest.substr(0, sp);
        rest = sp == std::string_view::npos ? std::string_view{} : rest.substr(sp);
        long v = 0;
        if (word.empty() || !wordNumber(word, v))
            continue;
        switch (word[0]) {
        case 'N':
            r.number = v;
            break;
        case 'P':
            r.plannerFree = static_cast<int>(v);
            break;
        case 'B':
            r.bufferFree = static_cast<int>(v);
            break;
        default:
            break;
        }
    }
}

long resendNumber(std::string_view rest) {
    rest = trim(rest);
    long v = -1;
    auto [p, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), v);
    (void)p;
    return ec == std::errc() ? v : -1L;
}

// "<code> <text>": an alarm's or an action's.
void takeCodeAndText(std::string_view rest, Reply& r) {
    rest = trim(rest);
    const std::size_t sp = rest.find(' ');
    r.code = std::string(rest.substr(0, sp));
    r.text = sp == std::string_view::npos ? std::string() : std::string(trim(rest.substr(sp)));
}

} // namespace

Reply parseReply(std::string_view raw) {
    const std::string_view line = trim(raw);
    Reply r;
    if (line == "ok" || startsWith(line, "ok ")) {
        r.kind = Reply::Kind::Ok;
        takeOkWords(line.substr(2), r);
        return r;
    }
    if (startsWith(line, "Resend:") || startsWith(line, "rs ")) {
        r.kind = Reply::Kind::Resend;
        r.number = resendNumber(line.substr(line[0] == 'R' ? 7 : 3));
        if (r.number >= 0)
            return r;
    }
    if (startsWith(line, "echo:busy:")) {
        r.kind = Reply::Kind::Busy;
        r.text = std::string(trim(line.substr(10)));
        return r;
    }
    if (startsWith(line, "Error:ALARM:")) {
        r.kind = Reply::Kind::Alarm;
        takeCodeAndText(line.substr(12), r);
        return r;
    }
    if (startsWith(line, "Error:")) {
        r.kind = Reply::Kind::Error;
        r.text = std::string(trim(line.substr(6)));
        return r;
    }
    if (startsWith(line, "//action:")) {
        r.kind = Reply::Kind::Action;
        takeCodeAndText(line.substr(9), r);
        return r;
    }
    if (line == "start") {
        r.kind = Reply::Kind::Start;
        return r;
    }
    r.kind = Reply::Kind::Text;
    r.number = -1;
    r.text = std::string(line);
    return r;
}

} // namespace delta::device
