// What the firmware refuses of a command line whatever state it is in: the commands and words it takes, and value
// ranges.
//
// Header-only, C++14 (Debian's avr-gcc 5.4), no heap. The firmware refuses by these rules
// (firmware/core/commands.cpp, with the texts below after "Error:"), and the host's job check
// (core/program/job_check.cpp, checkJob) applies them to every line of a job before anything is
// sent, so a job the check passes is not refused by the firmware for its words (docs/protocol.md,
// Commands). What depends on the machine (homed, reach, motors on) is checked where it is known.
#pragma once

#include <stdint.h>

#include "core/portable/gcode_words.h"
#include "core/portable/protocol.h"

namespace delta {
namespace portable {
namespace rules {

constexpr float kDwellMaxMs = 3600000.0f;  // G4 P<ms> / S<s>: 0..3600 s
constexpr float kServoMaxDeg = 180.0f;     // M280 S: 0..180 degrees
constexpr float kGripperServo = 0.0f;      // M280 P: the gripper's servo only
constexpr float kAutoReportMaxS = 3600.0f; // M154 S: 0..3600 s

// The firmware's refusal texts for these ranges (after "Error:").
constexpr const char* kDwellRange = "G4: dwell must be 0..3600 s";
constexpr const char* kServoOnly = "M280: only servo P0 (the gripper)";
constexpr const char* kServoRange = "M280: S must be an angle 0..180";
constexpr const char* kFeedPositive = "G1: F must be a positive feed in mm/min";
constexpr const char* kAutoReportRange = "M154: S must be 0..3600 s";

// Parameters each command takes; nullptr: a command the firmware does not know. G20 (inches) is
// not among them: the firmware works in millimetres only (G21).
constexpr const char* commandWords(char letter, int32_t code) {
    if (letter == 'G') {
        switch (code) {
        case 0:
        case 1:
            return "XYZF";
        case 4:
            return "PS";
        case 28:
            return "XYZ";
        case 21: // millimetres: the only unit, accepted so G-code from CAM tools runs unchanged
        case 90:
        case 91:
            return "";
        case 92:
            return "XYZ";
        }
        return nullptr;
    }
    switch (code) {
    case 17:
    case 18:
    case 84:
        return "";
    case 105:
        return "ST";
    case 108:
    case 112:
    case 410:
    case 400:
    case 500:
    case 501:
    case 502:
    case 503:
    case 999:
    case 114:
    case 115:
    case 119:
        return "";
    case 110:
        return "N";
    case 154:
        return "S";
    case 280:
        return "PS";
    case 301:
        return "CPIDFV";
    case 303:
        return "CSHNUR";
    case 665:
        return "CXYHLKABTSZ";
    case protocol::mcode::kStrongFraming:
        return "S";
    case protocol::mcode::kStepCapture:
        return "CSTR";
    case protocol::mcode::kJog:
        return "CDF";
    case protocol::mcode::kMotionLimits:
        return "VAJRHLI";
    case protocol::mcode::kPositionLimits:
        return "TSEDW";
    case protocol::mcode::kHaltOnRefusal:
        return "S";
    case protocol::mcode::kJobLineCount:
        return "ST";
    case protocol::mcode::kTrace:
        return "S";
    }
    return nullptr;
}

// Whether command letter+code takes exactly `words` (in this order): the firmware states each
// handler's words beside it and checks them against this table when compiling.
constexpr bool takesWords(char letter, int32_t code, const char* words) {
    const char* w = commandWords(letter, code);
    if (w == nullptr)
        return false;
    while (*w != 0 && *w == *words) {
        ++w;
        ++words;
    }
    return *w == *words;
}

// G4's dwell in ms: S<s> or P<ms> (none: 0).
inline float dwellMs(const Words& w) {
    return w.hasNumber('S') ? w.get('S') * 1000.0f : w.get('P', 0);
}
inline bool dwellOk(float ms) {
    return ms >= 0 && ms <= kDwellMaxMs;
}
inline bool servoAngleOk(float deg) {
    return deg >= 0 && deg <= kServoMaxDeg;
}
inline bool autoReportOk(float s) {
    return s >= 0 && s <= kAutoReportMaxS;
}
inline bool feedOk(const Words& w) {
    return !w.has('F') || w.get('F', -1) > 0;
}

enum class Rule : uint8_t {
    None,           // the words pass
    UnknownCommand, // commandWords() has no entry
    UnexpectedWord, // `field` is not a parameter of the command
    Range,          // `field` is outside its range: `text` is the firmware's refusal
};

struct Refusal {
    Rule rule = Rule::None;
    char field = 0;             // the word at fault (0: the command)
    const char* text = nullptr; // Range: the firmware's text
};

inline Refusal refusal(Rule rule, char field, const char* text) {
    Refusal r;
    r.rule = rule;
    r.field = field;
    r.text = text;
    return r;
}

// The refusals of a parsed command that depend on its words alone, in the firmware's order (of
// the ranges, those of the commands a job file may hold: G0/G1, G4, M280, M154).
inline Refusal wordRefusal(const Words& w) {
    const char* allowed = commandWords(w.letter, w.code);
    if (!allowed)
        return refusal(Rule::UnknownCommand, 0, nullptr);
    for (uint8_t l = 0; l < 26; ++l) {
        if (((w.present >> l) & 1u) == 0)
            continue;
        bool known = false;
        for (const char* a = allowed; *a; ++a)
            known = known || *a == static_cast<char>('A' + l);
        if (!known)
            return refusal(Rule::UnexpectedWord, static_cast<char>('A' + l), nullptr);
    }
    if (w.letter == 'G' && (w.code == 0 || w.code == 1) && !feedOk(w))
        return refusal(Rule::Range, 'F', kFeedPositive);
    if (w.letter == 'G' && w.code == 4 && !dwellOk(dwellMs(w)))
        return refusal(Rule::Range, w.hasNumber('S') ? 'S' : 'P', kDwellRange);
    if (w.letter == 'M' && w.code == 280) {
        if (w.get('P', 0) != kGripperServo)
            return refusal(Rule::Range, 'P', kServoOnly);
        if (!servoAngleOk(w.get('S', -1)))
            return refusal(Rule::Range, 'S', kServoRange);
    }
    if (w.letter == 'M' && w.code == 154 && !autoReportOk(w.get('S', 0)))
        return refusal(Rule::Range, 'S', kAutoReportRange);
    return Refusal();
}

} // namespace rules
} // namespace portable
} // namespace delta
