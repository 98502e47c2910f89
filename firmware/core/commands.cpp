// The firmware's G/M command handlers and multi-line reports (docs/protocol.md, "Commands").
#include "firmware/core/firmware.h"

#include <math.h>
#include <string.h>

#include "core/portable/command_rules.h"
#include "core/portable/crc16.h"
#include "core/portable/motion_plan.h"
#include "firmware/core/critical.h"
#include "firmware/core/flash_text.h"

namespace delta {
namespace fw {

namespace {
constexpr float kRate = static_cast<float>(Hal::kControlRateHz);
namespace mc = portable::protocol::mcode;

// M115's capabilities, each printed as Cap:<name>:1 (then Cap:RX_BUFFER:<bytes>): in flash, one
// name after the other, each ended by a 0 (as an array of literals they took ~130 bytes of the
// Mega's RAM).
constexpr char kCapNames[] DELTA_FW_FLASH_ARRAY = DELTA_PROTOCOL_CAP_NAMES;
constexpr uint16_t kCapCount = static_cast<uint16_t>(portable::protocol::Cap::Count);

// The i-th name of kCapNames.
const FlashText* capName(uint16_t i) {
    const FlashText* names = reinterpret_cast<const FlashText*>(kCapNames);
    unsigned at = 0;
    for (; i > 0; --i)
        while (flashChar(names, at++) != 0) {
        }
    return reinterpret_cast<const FlashText*>(kCapNames + at);
}

// The refusal of an on/off switch's value (M1100, M1107, M1108): one text in RAM for all three.
const char kS0OrS1[] = ": S0 or S1";

bool allInRange(const Words& w, const char* letters, float lo, float hi, char& bad) {
    for (const char* l = letters; *l; ++l) {
        if (w.hasNumber(*l)) {
            const float v = w.get(*l);
            if (!(v >= lo && v <= hi)) {
                bad = *l;
                return false;
            }
        }
    }
    return true;
}
} // namespace

bool Firmware::refuseMotion() {
    if (alarm_ != Alarm::None) {
        error("alarm ", portable::protocol::alarmCode(alarm_), ": send M999");
        return true;
    }
    if (!homed_) {
        error("not homed: send G28");
        return true;
    }
    if (!enabled_) { // M18/M84: the tick plays no move while they are off (a queued one would wait forever)
        out_.begin().str(portable::protocol::kError).str(DELTA_FW_FLASH("motors off: send M17")).end();
        return true;
    }
    return false;
}

Firmware::Exec Firmware::columnSelect(const Words& w, uint8_t& column) {
    if (!w.hasNumber('C')) {
        out_.begin().str("Error:").chr(w.letter).num(w.code).str(": column C0..C2 (or CA..CC) required").end();
        return Exec::Refused;
    }
    const float c = w.get('C');
    if (!(c == 0.0f || c == 1.0f || c == 2.0f)) {
        out_.begin().str("Error:").chr(w.letter).num(w.code).str(": no column C").fixed(c, 2).str(" (C0..C2)").end();
        return Exec::Refused;
    }
    column = static_cast<uint8_t>(c);
    return Exec::Done;
}

bool Firmware::checkPath(const float from[3], const float to[3]) {
    // The target and points every 5 mm along the line must be reachable (a straight line between
    // two reachable poses can leave the workspace near its edge).
    float d2 = 0;
    for (int i = 0; i < 3; ++i)
        d2 += (to[i] - from[i]) * (to[i] - from[i]);
    int n = static_cast<int>(sqrtf(d2) / 5.0f) + 1;
    if (n > 32)
        n = 32;
    for (int k = n; k >= 1; --k) {
        const float f = static_cast<float>(k) / static_cast<float>(n);
        float p[3];
        for (int i = 0; i < 3; ++i)
            p[i] = from[i] + (to[i] - from[i]) * f;
        const portable::ReachResult<float> r = portable::checkPose(geometry_, p[0], p[1], p[2]);
        if (r.reach != portable::Reach::Ok) {
            out_.begin()
                .str("Error:unreachable X")
                .fixed(to[0] + offset_[0], 2)
                .str(" Y")
                .fixed(to[1] + offset_[1], 2)
                .str(" Z")
                .fixed(to[2] + offset_[2], 2)
                .str(": ")
                .str(portable::reachName(r.reach));
            if (r.column >= 0)
                out_.str(" (column ").chr(static_cast<char>('A' + r.column)).chr(')');
            if (k != n)
                out_.str(" on the way");
            out_.end();
            return false;
        }
    }
    return true;
}

// The words each command takes are stated beside its handler (DELTA_FW_TAKES) and checked, when
// compiling, against core/portable/command_rules.h: the one table the firmware refuses by
// (wordRefusal) and the host's job check applies. The handlers are `inline` (defined and called
// only here), so avr-gcc folds them into the dispatch as it did the one switch; out of line they
// cost the Mega ~500 bytes more flash.
#define DELTA_FW_TAKES(letter, code, words)                                                                            \
    static_assert(portable::rules::takesWords((#letter)[0], code, words),                                              \
                  "the words " #words " of " #letter " " #code " are not those of core/portable/command_rules.h")

Firmware::Exec Firmware::run(const Words& w, const char* text) {
    (void)text;
    // The refusals that depend on the words alone (the host's job check applies the same rules).
    const portable::rules::Refusal refused = portable::rules::wordRefusal(w);
    if (refused.rule != portable::rules::Rule::None)
        return refuseWords(w, refused);
    return w.letter == 'G' ? runG(w) : runM(w);
}

Firmware::Exec Firmware::refuseWords(const Words& w, const portable::rules::Refusal& refused) {
    switch (refused.rule) {
    case portable::rules::Rule::None:
    case portable::rules::Rule::UnknownCommand:
        break;
    case portable::rules::Rule::UnexpectedWord:
        out_.begin().str("Error:").chr(w.letter).num(w.code).str(": unexpected word ").chr(refused.field).end();
        return Exec::Refused;
    case portable::rules::Rule::Range:
        error(refused.text);
        return Exec::Refused;
    }
    return refuseUnknown(w);
}

Firmware::Exec Firmware::refuseUnknown(const Words& w) {
    out_.begin().str("Error:unknown command ").chr(w.letter).num(w.code).end();
    return Exec::Refused;
}

// One line per code; the words each takes are at its handler.
// clang-format off
Firmware::Exec Firmware::runG(const Words& w) {
    switch (w.code) {
    case 0: return moveTo(w, true);
    case 1: return moveTo(w, false);
    case 4: return dwell(w);
    case 21: return millimetres(w);
    case 28: return home(w);
    case 90: return absoluteMode(w);
    case 91: return relativeMode(w);
    case 92: return setPosition(w);
    }
    return refuseUnknown(w);
}

Firmware::Exec Firmware::runM(const Words& w) {
    switch (w.code) {
    case 17: return motorsOn(w);
    case 18: return motorsOff(w);
    case 84: return motorsOff(w);
    case 105: return temperatures(w);
    case 108: return actedOnArrival(w);
    case 110: return lineNumber(w);
    case 112: return actedOnArrival(w);
    case 114: return positionReport(w);
    case 115: return capabilities(w);
    case 119: return endstops(w);
    case 154: return autoReport(w);
    case 280: return servo(w);
    case 301: return pidGains(w);
    case 303: return autotune(w);
    case 400: return waitForMoves(w);
    case 410: return actedOnArrival(w);
    case 500: return storeSettings(w);
    case 501: return loadSettings(w);
    case 502: return factorySettings(w);
    case 503: return settingsReport(w);
    case 665: return geometrySettings(w);
    case 999: return clearAlarm(w);
    case mc::kStrongFraming: return strongFraming(w);
    case mc::kStepCapture: return stepCapture(w);
    case mc::kJog: return jog(w);
    case mc::kMotionLimits: return motionLimits(w);
    case mc::kPositionLimits: return positionLimits(w);
    case mc::kHaltOnRefusal: return haltOnRefusal(w);
    case mc::kJobLineCount: return jobLineCount(w);
    case mc::kTrace: return traceSamples(w);
    }
    return refuseUnknown(w);
}
// clang-format on

bool Firmware::idleRun() const {
    return planner_.idle() && mode_ == Mode::Run && !moving_;
}

bool Firmware::refuseInAlarm() {
    if (alarm_ == Alarm::None)
        return false;
    error("alarm ", portable::protocol::alarmCode(alarm_), ": send M999");
    return true;
}

Firmware::Exec Firmware::startWait(Wait wait) {
    wait_ = wait;
    nextBusyTick_ = ticks_ + msToTicks(portable::protocol::kBusyIntervalMs);
    return Exec::Started;
}

Firmware::Exec Firmware::startReport(Report report, uint16_t first, uint16_t end) {
    wait_ = Wait::Report;
    report_ = report;
    reportIndex_ = first;
    reportEnd_ = end;
    return Exec::Started;
}

// The mode the tick takes over at its next run (the caller holds the critical section).
void Firmware::startMode(Mode mode) {
    modeDone_ = false;
    modeFailed_ = false;
    mode_ = mode;
}

DELTA_FW_TAKES(G, 0, "XYZF");
DELTA_FW_TAKES(G, 1, "XYZF");
Firmware::Exec Firmware::moveTo(const Words& w, bool rapid) {
    if (refuseMotion())
        return Exec::Refused;
    for (const char* l = "XYZ"; *l; ++l) {
        if (w.has(*l) && !w.hasNumber(*l)) {
            out_.begin().str("Error:G").num(w.code).str(": ").chr(*l).str(" needs a number").end();
            return Exec::Refused;
        }
    }
    if (planner_.freeSlots() == 0)
        return Exec::Retry;
    if (w.has('F'))
        feedMmPerS_ = w.get('F') / 60.0f;
    float target[3], machine[3], from[3];
    static const char kAxes[] = "XYZ";
    for (int i = 0; i < 3; ++i) {
        const char l = kAxes[i];
        target[i] = w.hasNumber(l) ? (absolute_ ? w.get(l) : logical_[i] + w.get(l)) : logical_[i];
        machine[i] = target[i] - offset_[i];
        from[i] = planner_.endPosition()[i];
    }
    if (!checkPath(from, machine))
        return Exec::Refused;
    const portable::plan::Limits limits = {settings_.maxSpeedMmPerS, settings_.accelMmPerS2,
                                           settings_.junctionDeviationMm, settings_.runnerMaxMmPerS};
    const float speed = portable::plan::moveSpeed(geometry_, limits, from, machine, rapid, feedMmPerS_);
    {
        Critical cs(hal_);
        // Tagged with its job line (M1108's count, as execute() counts it), for the executing-line report.
        planner_.append(machine, speed, settings_.accelMmPerS2, settings_.junctionDeviationMm,
                        jobCounting_ ? jobLines_ + 1 : 0);
    }
    lastAppendTick_ = ticks_;
    for (int i = 0; i < 3; ++i)
        logical_[i] = target[i];
    return Exec::Done;
}

DELTA_FW_TAKES(G, 4, "PS");
inline Firmware::Exec Firmware::dwell(const Words& w) {
    const float ms = portable::rules::dwellMs(w); // within its range (wordRefusal)
    if (!motionDone())
        return Exec::Retry;
    waitUntilTick_ = ticks_ + msToTicks(static_cast<uint32_t>(ms));
    return startWait(Wait::Dwell);
}

DELTA_FW_TAKES(G, 21, "");
inline Firmware::Exec Firmware::millimetres(const Words&) {
    return Exec::Done; // the only unit
}

DELTA_FW_TAKES(G, 28, "XYZ");
inline Firmware::Exec Firmware::home(const Words&) {
    if (refuseInAlarm())
        return Exec::Refused;
    if (!idleRun())
        return Exec::Retry;
    enableMotors();
    {
        Critical cs(hal_);
        homing_.start(pos_, ticks_);
        homed_ = false;
        startMode(Mode::Homing);
    }
    for (int i = 0; i < 3; ++i)
        offset_[i] = 0;
    return startWait(Wait::Homing);
}

DELTA_FW_TAKES(G, 90, "");
inline Firmware::Exec Firmware::absoluteMode(const Words&) {
    absolute_ = true;
    return Exec::Done;
}

DELTA_FW_TAKES(G, 91, "");
inline Firmware::Exec Firmware::relativeMode(const Words&) {
    absolute_ = false;
    return Exec::Done;
}

DELTA_FW_TAKES(G, 92, "XYZ");
inline Firmware::Exec Firmware::setPosition(const Words& w) {
    if (!idleRun())
        return Exec::Retry;
    static const char kAxes[] = "XYZ";
    for (int i = 0; i < 3; ++i) {
        if (w.hasNumber(kAxes[i])) {
            offset_[i] = w.get(kAxes[i]) - cart_[i];
            logical_[i] = w.get(kAxes[i]);
        }
    }
    return Exec::Done;
}

DELTA_FW_TAKES(M, 17, "");
inline Firmware::Exec Firmware::motorsOn(const Words&) {
    if (refuseInAlarm())
        return Exec::Refused;
    enableMotors();
    syncFromTick();
    return Exec::Done;
}

DELTA_FW_TAKES(M, 18, "");
DELTA_FW_TAKES(M, 84, "");
inline Firmware::Exec Firmware::motorsOff(const Words&) {
    if (!motionDone())
        return Exec::Retry;
    Critical cs(hal_);
    enabled_ = false;
    hal_.setMotorsEnabled(false);
    return Exec::Done;
}

DELTA_FW_TAKES(M, 105, "ST");
inline Firmware::Exec Firmware::temperatures(const Words&) {
    return Exec::Done; // no heaters: an ok for hosts that poll
}

DELTA_FW_TAKES(M, 108, "");
DELTA_FW_TAKES(M, 112, "");
DELTA_FW_TAKES(M, 410, "");
inline Firmware::Exec Firmware::actedOnArrival(const Words&) {
    return Exec::Done; // M112/M410/M108 acted on arrival (emergency parser)
}

DELTA_FW_TAKES(M, 110, "N");
inline Firmware::Exec Firmware::lineNumber(const Words&) {
    // The numbering is the framing's; a host starting over also ends a halt (M1107)
    haltOnRefusal_ = halted_ = false;
    jobCounting_ = false; // and the job line count (M1108), kept for it to read
    Critical cs(hal_);
    trace_.start(0); // and the trace (M1109)
    return Exec::Done;
}

DELTA_FW_TAKES(M, 114, "");
inline Firmware::Exec Firmware::positionReport(const Words&) {
    reportPosition();
    return Exec::Done;
}

DELTA_FW_TAKES(M, 115, "");
inline Firmware::Exec Firmware::capabilities(const Words&) {
    return startReport(Report::M115, 0, static_cast<uint16_t>(3 + kCapCount)); // name, caps, RX_BUFFER, TRACE_MAX_HZ
}

DELTA_FW_TAKES(M, 119, "");
inline Firmware::Exec Firmware::endstops(const Words&) {
    out_.begin().str("Reporting endstop status").end();
    for (uint8_t i = 0; i < 3; ++i)
        out_.begin().chr(static_cast<char>('A' + i)).str(switchOpen_[i] ? ": TRIGGERED" : ": open").end();
    return Exec::Done;
}

DELTA_FW_TAKES(M, 154, "S");
inline Firmware::Exec Firmware::autoReport(const Words& w) {
    const float s = w.get('S', 0); // within its range (wordRefusal)
    autoReportS_ = static_cast<uint16_t>(s);
    nextAutoReportTick_ = ticks_ + static_cast<uint32_t>(autoReportS_) * Hal::kControlRateHz;
    return Exec::Done;
}

DELTA_FW_TAKES(M, 280, "PS");
inline Firmware::Exec Firmware::servo(const Words& w) {
    const float s = w.get('S', -1); // servo P0, S within its range (wordRefusal)
    // In order with the motion: the gripper acts where the moves before it end (the thesis'
    // gripper command per point), not while the effector is still on its way there.
    if (!motionDone())
        return Exec::Retry;
    // Arduino Servo's mapping (the thesis' gripper): 0° = 544 µs, 180° = 2400 µs.
    hal_.setServoPulseUs(0, static_cast<uint16_t>(544.0f + s * (2400.0f - 544.0f) / 180.0f + 0.5f));
    return Exec::Done;
}

DELTA_FW_TAKES(M, 301, "CPIDFV");
inline Firmware::Exec Firmware::pidGains(const Words& w) {
    const bool set = w.has('P') || w.has('I') || w.has('D') || w.has('F') || w.has('V');
    if (!set && !w.has('C'))
        return startReport(Report::Settings, 4, 7);
    uint8_t c = 0;
    if (columnSelect(w, c) != Exec::Done)
        return Exec::Refused;
    if (!set)
        return startReport(Report::Settings, static_cast<uint16_t>(4 + c), static_cast<uint16_t>(5 + c));
    char bad = 0;
    if (!allInRange(w, "PIDFV", 0.0f, 10000.0f, bad)) {
        out_.begin().str("Error:M301: ").chr(bad).str(" must be 0..10000").end();
        return Exec::Refused;
    }
    ColumnSettings& cs = settings_.column[c];
    cs.kp = w.get('P', cs.kp);
    cs.ki = w.get('I', cs.ki);
    cs.kd = w.get('D', cs.kd);
    cs.frictionPwm = w.get('F', cs.frictionPwm);
    cs.feedForward = w.get('V', cs.feedForward);
    Critical crit(hal_);
    applySettings(); // the integral is kept as a sum of ki·e: the change is bumpless
    return Exec::Done;
}

DELTA_FW_TAKES(M, 303, "CSHNUR");
inline Firmware::Exec Firmware::autotune(const Words& w) {
    if (refuseMotion())
        return Exec::Refused;
    uint8_t c = 0;
    if (columnSelect(w, c) != Exec::Done)
        return Exec::Refused;
    const float s = w.get('S', 80), h = w.get('H', 5), n = w.get('N', 5), r = w.get('R', 0);
    if (!(s >= 1 && s <= Hal::kMaxDuty) || !(h >= 0 && h <= 1000) || !(n >= 1 && n <= 20) ||
        !(r == 0 || (r >= 5 && r <= 1000))) {
        error("M303: S relay duty 1..255, H hysteresis 0..1000 counts, N cycles 1..20, R sample ms 0 or 5..1000");
        return Exec::Refused;
    }
    if (!idleRun() || !motionDone())
        return Exec::Retry;
    enableMotors();
    {
        Critical cs(hal_);
        modeColumn_ = c;
        tune_.start(s, h, static_cast<uint8_t>(n), sp_[c], pos_[c], ticks_,
                    static_cast<uint16_t>(msToTicks(static_cast<uint32_t>(r))));
        startMode(Mode::Autotune);
    }
    applyTune_ = w.get('U', 0) != 0.0f;
    return startWait(Wait::Autotune);
}

DELTA_FW_TAKES(M, 400, "");
inline Firmware::Exec Firmware::waitForMoves(const Words&) {
    return startWait(Wait::Motion);
}

DELTA_FW_TAKES(M, 500, "");
inline Firmware::Exec Firmware::storeSettings(const Words&) {
    sealSettings(settings_);
    if (!hal_.storeSettings(reinterpret_cast<const uint8_t*>(&settings_), sizeof settings_)) {
        error("M500: settings could not be stored");
        return Exec::Refused;
    }
    out_.begin().str("echo:settings stored").end();
    return Exec::Done;
}

// settings_ changed: the tick takes them over (the caller checked idleRun()).
void Firmware::takeSettings() {
    {
        Critical cs(hal_);
        applySettings();
    }
    syncFromTick();
}

DELTA_FW_TAKES(M, 501, "");
inline Firmware::Exec Firmware::loadSettings(const Words&) {
    if (!idleRun())
        return Exec::Retry;
    Settings stored;
    if (!loadStored(stored)) {
        error("M501: no valid settings stored");
        return Exec::Refused;
    }
    settings_ = stored;
    takeSettings();
    out_.begin().str("echo:settings loaded").end();
    return Exec::Done;
}

DELTA_FW_TAKES(M, 502, "");
inline Firmware::Exec Firmware::factorySettings(const Words&) {
    if (!idleRun())
        return Exec::Retry;
    defaultSettings(settings_);
    takeSettings();
    out_.begin().str("echo:factory settings (not stored: M500 stores)").end();
    return Exec::Done;
}

DELTA_FW_TAKES(M, 503, "");
inline Firmware::Exec Firmware::settingsReport(const Words&) {
    return startReport(Report::Settings, 0, 9);
}

DELTA_FW_TAKES(M, 665, "CXYHLKABTSZ");
inline Firmware::Exec Firmware::geometrySettings(const Words& w) {
    const bool columnValues =
        w.has('X') || w.has('Y') || w.has('H') || w.has('L') || w.has('K') || w.has('A') || w.has('B');
    const bool globalValues = w.has('T') || w.has('S') || w.has('Z');
    if (!columnValues && !globalValues)
        return startReport(Report::Settings, 0, 4);
    if (!idleRun())
        return Exec::Retry;
    Settings next = settings_;
    if (columnValues) {
        uint8_t c = 0;
        if (columnSelect(w, c) != Exec::Done)
            return Exec::Refused;
        ColumnSettings& cs = next.column[c];
        cs.axisX = w.get('X', cs.axisX);
        cs.axisY = w.get('Y', cs.axisY);
        cs.heightMm = w.get('H', cs.heightMm);
        cs.linkMm = w.get('L', cs.linkMm);
        cs.countsPerMm = w.get('K', cs.countsPerMm);
        cs.minDropMm = w.get('A', cs.minDropMm);
        cs.maxDropMm = w.get('B', cs.maxDropMm);
        if (!(cs.heightMm > 0 && cs.linkMm > 0 && cs.countsPerMm > 0 && cs.minDropMm >= 0 &&
              cs.maxDropMm > cs.minDropMm && cs.maxDropMm <= cs.heightMm)) {
            error("M665: need H > 0, L > 0, K > 0, 0 <= A < B <= H");
            return Exec::Refused;
        }
    }
    next.maxTiltDeg = w.get('T', next.maxTiltDeg);
    next.singularityMarginDeg = w.get('S', next.singularityMarginDeg);
    next.minZMm = w.get('Z', next.minZMm);
    if (!(next.maxTiltDeg > 0 && next.maxTiltDeg < 90 && next.singularityMarginDeg >= 0 &&
          next.singularityMarginDeg < 90)) {
        error("M665: need 0 < T < 90 and 0 <= S < 90 degrees");
        return Exec::Refused;
    }
    portable::Geometry<float> g;
    settingsGeometry(next, g);
    if (!portable::ForwardSolver<float>(g).valid) {
        error("M665: columns are collinear");
        return Exec::Refused;
    }
    settings_ = next;
    takeSettings();
    return Exec::Done;
}

DELTA_FW_TAKES(M, 999, "");
inline Firmware::Exec Firmware::clearAlarm(const Words&) {
    if (alarm_ != Alarm::None) {
        Critical cs(hal_);
        alarm_ = Alarm::None;
        out_.begin().str("echo:alarm cleared: motors off, send G28").end();
    }
    return Exec::Done;
}

// An on/off switch's S0 or S1; false (refused, with the command named) for anything else.
bool Firmware::switchValue(const Words& w, const char* command, bool& on) {
    const float s = w.get('S', -1);
    if (s != 0.0f && s != 1.0f) {
        error(command, kS0OrS1);
        return false;
    }
    on = s == 1.0f;
    return true;
}

DELTA_FW_TAKES(M, mc::kStrongFraming, "S");
inline Firmware::Exec Firmware::strongFraming(const Words& w) {
    bool on = false;
    if (!switchValue(w, DELTA_PROTOCOL_M_STRONG_FRAMING, on))
        return Exec::Refused;
    pendingStrong_ = true;
    pendingStrongValue_ = on;
    return Exec::Done;
}

DELTA_FW_TAKES(M, mc::kStepCapture, "CSTR");
inline Firmware::Exec Firmware::stepCapture(const Words& w) {
    if (refuseMotion())
        return Exec::Refused;
    uint8_t c = 0;
    if (columnSelect(w, c) != Exec::Done)
        return Exec::Refused;
    const float step = w.get('S', 0), tMs = w.get('T', 0), r = w.get('R', 1);
    if (!(r >= 1 && r <= 1000) || !(tMs >= 1) || step == 0.0f || !(fabsf(step) <= 100000.0f)) {
        error(DELTA_PROTOCOL_M_STEP_CAPTURE ": need S<step counts> (not 0), T<ms> >= 1, R<decimation> 1..1000");
        return Exec::Refused;
    }
    const float samples = floorf(tMs * static_cast<float>(Hal::kControlRateHz) / 1000.0f / r);
    if (samples < 1 || samples > kCaptureSamples) {
        out_.begin()
            .str("Error:" DELTA_PROTOCOL_M_STEP_CAPTURE ": T/R gives ")
            .fixed(samples, 0)
            .str(" samples; 1..")
            .num(kCaptureSamples)
            .str(" fit (raise R)")
            .end();
        return Exec::Refused;
    }
    if (!idleRun() || !motionDone())
        return Exec::Retry;
    const ColumnSettings& cs = settings_.column[c];
    const float target = (sp_[c] + step) / cs.countsPerMm;
    if (target < cs.minDropMm || target > cs.maxDropMm) {
        error(DELTA_PROTOCOL_M_STEP_CAPTURE ": the step leaves the runner's travel");
        return Exec::Refused;
    }
    {
        Critical crit(hal_);
        modeColumn_ = c;
        capture_.start(sp_[c], static_cast<int32_t>(step), static_cast<uint16_t>(r), static_cast<uint16_t>(samples),
                       hal_.micros());
        sp_[c] = capture_.base() + static_cast<float>(capture_.step());
        startMode(Mode::Capture);
    }
    return startWait(Wait::Capture);
}

DELTA_FW_TAKES(M, mc::kJog, "CDF");
inline Firmware::Exec Firmware::jog(const Words& w) {
    if (refuseInAlarm())
        return Exec::Refused;
    uint8_t c = 0;
    if (columnSelect(w, c) != Exec::Done)
        return Exec::Refused;
    if (!w.hasNumber('D') || !(fabsf(w.get('D')) <= 1000.0f)) {
        error(DELTA_PROTOCOL_M_JOG ": D<mm> required (|D| <= 1000)");
        return Exec::Refused;
    }
    if (w.has('F') && !(w.get('F', -1) > 0)) {
        error(DELTA_PROTOCOL_M_JOG ": F must be a positive feed in mm/min");
        return Exec::Refused;
    }
    if (!idleRun() || !motionDone())
        return Exec::Retry;
    const ColumnSettings& cs = settings_.column[c];
    float speed = w.has('F') ? w.get('F') / 60.0f : settings_.jogMaxMmPerS;
    if (speed > settings_.jogMaxMmPerS)
        speed = settings_.jogMaxMmPerS;
    enableMotors();
    const float target = sp_[c] + w.get('D') * cs.countsPerMm;
    if (homed_ && (target / cs.countsPerMm < cs.minDropMm || target / cs.countsPerMm > cs.maxDropMm)) {
        error(DELTA_PROTOCOL_M_JOG ": the jog leaves the runner's travel");
        return Exec::Refused;
    }
    {
        Critical crit(hal_);
        modeColumn_ = c;
        jog_.start(target, (w.get('D') >= 0 ? 1.0f : -1.0f) * speed * cs.countsPerMm / kRate);
        startMode(Mode::Jog);
    }
    return startWait(Wait::Jog);
}

DELTA_FW_TAKES(M, mc::kMotionLimits, "VAJRHLI");
inline Firmware::Exec Firmware::motionLimits(const Words& w) {
    if (w.present == 0)
        return startReport(Report::Settings, 7, 8);
    char bad = 0;
    if (!allInRange(w, "VAJRHL", 0.0001f, 10000.0f, bad)) {
        out_.begin().str("Error:" DELTA_PROTOCOL_M_MOTION_LIMITS ": ").chr(bad).str(" must be > 0").end();
        return Exec::Refused;
    }
    if (w.has('I')) {
        const float d = w.get('I', 0);
        if (!(d >= 1 && d <= 16) || d != floorf(d)) {
            error(DELTA_PROTOCOL_M_MOTION_LIMITS ": I (IK divider) must be 1..16");
            return Exec::Refused;
        }
        if (!idleRun())
            return Exec::Retry;
        Critical cs(hal_);
        settings_.ikDivider = static_cast<uint8_t>(d);
    }
    settings_.maxSpeedMmPerS = w.get('V', settings_.maxSpeedMmPerS);
    settings_.accelMmPerS2 = w.get('A', settings_.accelMmPerS2);
    settings_.junctionDeviationMm = w.get('J', settings_.junctionDeviationMm);
    settings_.runnerMaxMmPerS = w.get('R', settings_.runnerMaxMmPerS);
    settings_.homingFastMmPerS = w.get('H', settings_.homingFastMmPerS);
    settings_.homingSlowMmPerS = w.get('L', settings_.homingSlowMmPerS);
    return Exec::Done;
}

DELTA_FW_TAKES(M, mc::kPositionLimits, "TSEDW");
inline Firmware::Exec Firmware::positionLimits(const Words& w) {
    if (w.present == 0)
        return startReport(Report::Settings, 8, 9);
    const float t = w.get('T', static_cast<float>(settings_.toleranceCounts));
    const float s = w.get('S', settings_.settleMs);
    const float e = w.get('E', static_cast<float>(settings_.maxFollowingCounts));
    const float d = w.get('D', settings_.stallDuty);
    const float sw = w.get('W', settings_.stallMs);
    if (!(t >= 0 && t <= 100000) || !(s >= 0 && s <= 60000) || !(e >= 1 && e <= 1000000) || e <= t ||
        !(d >= 0 && d <= Hal::kMaxDuty) || !(sw >= 10 && sw <= 2000)) {
        out_.begin()
            .str(portable::protocol::kError)
            .str(DELTA_FW_FLASH(
                DELTA_PROTOCOL_M_POSITION_LIMITS
                ": need T 0..100000 counts, S 0..60000 ms, E > T, D 0..255 duty (0: off), W 10..2000 ms"))
            .end();
        return Exec::Refused;
    }
    Critical cs(hal_);
    settings_.toleranceCounts = static_cast<int32_t>(t);
    settings_.settleMs = static_cast<uint16_t>(s);
    settings_.maxFollowingCounts = static_cast<int32_t>(e);
    settings_.stallDuty = static_cast<uint16_t>(d);
    settings_.stallMs = static_cast<uint16_t>(sw);
    stall_.configure(settings_.stallDuty, msToTicks(settings_.stallMs));
    toleranceQ4_ = settings_.toleranceCounts * 16;
    followingQ4_ = settings_.maxFollowingCounts * 16;
    return Exec::Done;
}

DELTA_FW_TAKES(M, mc::kHaltOnRefusal, "S");
inline Firmware::Exec Firmware::haltOnRefusal(const Words& w) {
    // Halt on refusal (a job): S1 arms it and clears a halt, S0 disarms it
    bool on = false;
    if (!switchValue(w, DELTA_PROTOCOL_M_HALT_ON_REFUSAL, on))
        return Exec::Refused;
    haltOnRefusal_ = on;
    halted_ = false;
    return Exec::Done;
}

DELTA_FW_TAKES(M, mc::kJobLineCount, "ST");
inline Firmware::Exec Firmware::jobLineCount(const Words& w) {
    // Job line count: S1 T<tag> starts it at 0, S0 stops it, bare reports it
    if (w.has('S')) {
        const float s = w.get('S', -1);
        const float t = w.get('T', 0);
        const bool start = s == 1.0f && t >= 1.0f && t <= 65535.0f;
        if (s != 0.0f && !start) {
            error(DELTA_PROTOCOL_M_JOB_LINE_COUNT, kS0OrS1, " T1..65535");
            return Exec::Refused;
        }
        if (s == 1.0f) {
            jobTag_ = static_cast<uint16_t>(t);
            jobLines_ = 0;
            execFrozen_ = false; // a new count's reports start afresh
            execPerMille_ = 0xFFFF;
            execDueTick_ = ticks_;
        }
        jobCounting_ = s == 1.0f;
        return Exec::Done;
    }
    out_.begin()
        .str(portable::protocol::kJobCountReport)
        .num(jobTag_)
        .str(" J")
        .num(jobLines_)
        .str(" S")
        .num(jobCounting_ ? 1 : 0)
        .end();
    return Exec::Done;
}

DELTA_FW_TAKES(M, mc::kTrace, "S");
inline Firmware::Exec Firmware::traceSamples(const Words& w) {
    // Trace: S<hz> samples every round(1000 / hz) ms from the next tick, S0 stops; the period first
    const float hz = w.get('S', -1);
    if (!(hz >= 0 && hz <= static_cast<float>(Trace::kMaxHz)) || hz != static_cast<float>(static_cast<int16_t>(hz))) {
        out_.begin()
            .str(portable::protocol::kError)
            .str(DELTA_FW_FLASH(DELTA_PROTOCOL_M_TRACE ": S must be 0.."))
            .num(static_cast<int32_t>(Trace::kMaxHz))
            .end();
        return Exec::Refused;
    }
    const int16_t rate = static_cast<int16_t>(hz);
    const uint16_t periodMs = rate > 0 ? static_cast<uint16_t>(portable::protocol::tracePeriodMs(rate)) : 0;
    {
        Critical cs(hal_);
        trace_.start(static_cast<uint16_t>(msToTicks(periodMs)));
    }
    out_.begin().str(DELTA_FW_FLASH(DELTA_PROTOCOL_TRACE_PERIOD)).num(periodMs).end();
    return Exec::Done;
}

bool Firmware::reportLine(uint16_t i) {
    if (i >= reportEnd_)
        return false;
    if (report_ == Report::M115)
        reportCapabilityLine(i);
    else if (report_ == Report::Capture)
        reportCaptureLine(i);
    else
        reportSettingsLine(i);
    return true;
}

void Firmware::reportCapabilityLine(uint16_t i) {
    if (i == 0) {
        out_.begin()
            .str("FIRMWARE_NAME:DeltaStudio ")
            .str(kFirmwareVersion)
            .str(" (board:")
            .str(hal_.boardName())
            .str(") SOURCE_CODE_URL:local PROTOCOL_VERSION:")
            .num(portable::protocol::kVersion)
            .str(" MACHINE_TYPE:LinearDelta3 EXTRUDER_COUNT:0")
            .end();
    } else if (i <= kCapCount) {
        out_.begin().str("Cap:").str(capName(static_cast<uint16_t>(i - 1))).str(":1").end();
    } else if (i == kCapCount + 1) { // not a Marlin capability: how many bytes of lines may wait unread
        out_.begin().str("Cap:").str(portable::protocol::kRxBufferCap).chr(':').num(kRxBufferBytes).end();
    } else { // the highest trace rate this board takes (M1109 S); the text in flash, not the Mega's RAM
        out_.begin()
            .str(DELTA_FW_FLASH("Cap:" DELTA_PROTOCOL_TRACE_MAX_HZ_CAP ":"))
            .num(static_cast<int32_t>(Trace::kMaxHz))
            .end();
    }
}

void Firmware::reportCaptureLine(uint16_t i) {
    if (i == 0) {
        reportCrc_ = portable::kCrc16Init;
        out_.begin()
            .str("CAP:BEGIN C")
            .num(modeColumn_)
            .str(" N")
            .num(capture_.count())
            .str(" DT")
            .num(static_cast<int32_t>(capture_.decimation()) * (1000000 / Hal::kControlRateHz))
            .str(" S")
            .num(capture_.step())
            .end();
    } else if (i <= capture_.count()) {
        const StepCapture::Sample& s = capture_.at(static_cast<uint16_t>(i - 1));
        out_.begin()
            .str("CAP:")
            .num(i - 1)
            .chr(',')
            .num(static_cast<int32_t>(s.tUs))
            .chr(',')
            .num(s.setpoint)
            .chr(',')
            .num(s.position)
            .chr(',')
            .num(s.output);
        reportCrc_ = portable::crc16Ccitt(out_.text(), out_.length(), reportCrc_);
        out_.end();
    } else {
        out_.begin().str("CAP:END CRC").hex(reportCrc_).end();
    }
}

// Settings, as the commands that set them (M503 order): M665 per column and global, M301 per
// column, M1105, M1106.
void Firmware::reportSettingsLine(uint16_t i) {
    if (i < 3) {
        const ColumnSettings& c = settings_.column[i];
        out_.begin()
            .str("echo:M665 C")
            .num(i)
            .str(" X")
            .fixed(c.axisX, 3)
            .str(" Y")
            .fixed(c.axisY, 3)
            .str(" H")
            .fixed(c.heightMm, 3)
            .str(" L")
            .fixed(c.linkMm, 3)
            .str(" K")
            .fixed(c.countsPerMm, 4)
            .str(" A")
            .fixed(c.minDropMm, 2)
            .str(" B")
            .fixed(c.maxDropMm, 2)
            .end();
    } else if (i == 3) {
        out_.begin()
            .str("echo:M665 T")
            .fixed(settings_.maxTiltDeg, 2)
            .str(" S")
            .fixed(settings_.singularityMarginDeg, 2)
            .str(" Z")
            .fixed(settings_.minZMm, 2)
            .end();
    } else if (i < 7) {
        reportPidLine(static_cast<uint8_t>(i - 4));
    } else {
        reportLimitsLine(i == 7);
    }
}

void Firmware::reportPidLine(uint8_t column) {
    const ColumnSettings& c = settings_.column[column];
    out_.begin()
        .str("echo:M301 C")
        .num(column)
        .str(" P")
        .fixed(c.kp, 4)
        .str(" I")
        .fixed(c.ki, 4)
        .str(" D")
        .fixed(c.kd, 4)
        .str(" F")
        .fixed(c.frictionPwm, 2)
        .str(" V")
        .fixed(c.feedForward, 4)
        .end();
}

// M1105's motion limits (motion true) or M1106's position limits.
void Firmware::reportLimitsLine(bool motion) {
    if (motion) {
        out_.begin()
            .str("echo:" DELTA_PROTOCOL_M_MOTION_LIMITS " V")
            .fixed(settings_.maxSpeedMmPerS, 2)
            .str(" A")
            .fixed(settings_.accelMmPerS2, 2)
            .str(" J")
            .fixed(settings_.junctionDeviationMm, 3)
            .str(" R")
            .fixed(settings_.runnerMaxMmPerS, 2)
            .str(" H")
            .fixed(settings_.homingFastMmPerS, 2)
            .str(" L")
            .fixed(settings_.homingSlowMmPerS, 2)
            .str(" I")
            .num(settings_.ikDivider)
            .end();
        return;
    }
    out_.begin()
        .str("echo:" DELTA_PROTOCOL_M_POSITION_LIMITS " T")
        .num(settings_.toleranceCounts)
        .str(" S")
        .num(settings_.settleMs)
        .str(" E")
        .num(settings_.maxFollowingCounts)
        .str(" D")
        .num(settings_.stallDuty)
        .str(" W")
        .num(settings_.stallMs)
        .end();
}

} // namespace fw
} // namespace delta
