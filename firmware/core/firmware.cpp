// Firmware core: receive path, command buffer, control tick (planner, IK, PID, homing, safety) and main loop.
#include "firmware/core/firmware.h"

#include <math.h>
#include <string.h>

#include "firmware/core/critical.h"
#include "firmware/core/flash_text.h"
#include "firmware/core/setpoint_units.h"

namespace delta {
namespace fw {

namespace {
constexpr float kDt = 1.0f / static_cast<float>(Hal::kControlRateHz);
constexpr float kRate = static_cast<float>(Hal::kControlRateHz);
constexpr uint32_t kStallTicks = msToTicks(1000); // all runners still this long: motion counts as done (stalled)
constexpr uint32_t kRestTicks = msToTicks(200);   // a runner at rest after a ramp
// A motion wait's settle bound beyond S (settleOverdue): the thesis plant with the default gains
// settles small moves within 0.6 s at T 3, 1.3 s at T 1 (tests/firmware/tst_plant_settle); the
// PID settles a 300-count step within 2 % in 0.8-1.0 s; all encoders still for 1 s ends a wait too.
constexpr uint16_t kSettleAllowanceMs = 3000;
// A runner whose count has not changed for this long, within T of a standing set point, is in
// position (holdInPosition): it stuck (a moving runner counts at least every 25 ms above 0.65 mm/s).
constexpr uint8_t kInPositionTicks = static_cast<uint8_t>(msToTicks(25));

} // namespace

Firmware::Firmware(Hal& hal) : hal_(hal) {
    defaultSettings(settings_);
    applySettings();
}

void Firmware::applySettings() {
    settingsGeometry(settings_, geometry_);
    for (uint8_t i = 0; i < 3; ++i) {
        const ColumnSettings& c = settings_.column[i];
        pid_[i].configure(c.kp, c.ki, c.kd, kDt, settings_.derivativeFilterHz, static_cast<float>(Hal::kMaxDuty),
                          c.frictionPwm, c.feedForward);
        const portable::Column<float>& k = geometry_.column[i];
        countsQPerMm_[i] = c.countsPerMm * static_cast<float>(Pid::kSetpointOne);
        countsQPerMmTick_[i] = countsQPerMm_[i] * kDt;
        const uint8_t bit = static_cast<uint8_t>(1u << i);
        if (fik::setColumn(ikQ_[i], k.axisX - k.effectorOffsetX, k.axisY - k.effectorOffsetY, k.heightMm, k.linkMm,
                           countsQPerMm_[i]))
            ikFixed_ = static_cast<uint8_t>(ikFixed_ | bit);
        else
            ikFixed_ = static_cast<uint8_t>(ikFixed_ & ~bit);
    }
    ikHist_ = 0;
    stall_.configure(settings_.stallDuty, msToTicks(settings_.stallMs));
    toleranceQ4_ = settings_.toleranceCounts * 16;
    followingQ4_ = settings_.maxFollowingCounts * 16;
}

bool Firmware::loadStored(Settings& s) {
    uint8_t* bytes = reinterpret_cast<uint8_t*>(&s);
    if (hal_.loadSettings(bytes, sizeof s) && settingsValid(s))
        return true;
    // A record of an older firmware (its own size): upgraded, the new fields at their defaults.
    return hal_.loadSettings(bytes, kSettingsV1Bytes) && upgradeSettings(s);
}

void Firmware::begin() {
    Settings stored;
    const bool loaded = loadStored(stored);
    if (loaded) {
        settings_ = stored;
        applySettings();
    }
    hal_.setMotorsEnabled(false);
    for (uint8_t i = 0; i < 3; ++i)
        hal_.setMotorDuty(i, 0);
    out_.begin().str(portable::protocol::kStart).end();
    out_.begin()
        .str("echo:DeltaStudio firmware ")
        .str(kFirmwareVersion)
        .str(" board:")
        .str(hal_.boardName())
        .str(" protocol:")
        .num(portable::protocol::kVersion)
        .end();
    out_.begin().str(loaded ? "echo:settings loaded" : "echo:settings: factory defaults (nothing stored)").end();
    out_.flush(hal_);
}

// ---------------------------------------------------------------- receive interrupt

void Firmware::onRxByte(uint8_t byte) {
    switch (emergency_.feed(byte)) {
    case EmergencyParser::Event::Estop:
        estopRequest_ = true;
        flushMark_ = input_.storedLines();
        flushPending_ = true;
        break;
    case EmergencyParser::Event::QuickStop:
    case EmergencyParser::Event::JogCancel:
        quickStopRequest_ = true;
        flushMark_ = input_.storedLines();
        flushPending_ = true;
        break;
    case EmergencyParser::Event::Break:
        breakRequest_ = true;
        break;
    case EmergencyParser::Event::FeedHold:
    case EmergencyParser::Event::Resume:
        feedRequest_ = byte;
        return; // not part of a line
    case EmergencyParser::Event::None:
        break;
    }
    if (byte == portable::protocol::kJogCancelByte)
        return;
    input_.store(byte);
}

// ---------------------------------------------------------------- control tick

void Firmware::raiseAlarm(Alarm a, const FlashText* text, int8_t column, bool markFlush) {
    if (alarm_ != Alarm::None)
        return;
    alarm_ = a;
    alarmText_ = text;
    alarmColumn_ = column;
    alarmReported_ = false;
    enabled_ = false;
    hal_.setMotorsEnabled(false);
    for (uint8_t i = 0; i < 3; ++i) {
        duty_[i] = 0;
        hal_.setMotorDuty(i, 0);
        velQ_[i] = 0;
    }
    noteStop();
    planner_.abort();
    hold_ = HoldNone;
    moving_ = false;
    phase_ = 0;
    publishSetpoints();
    if (mode_ != Mode::Run) {
        failText_ = "alarm";
        modeFailed_ = true;
        mode_ = Mode::Run;
    }
    tickMode_ = Mode::Run; // the next mode the main loop starts is a new entry
    homed_ = false;
    if (markFlush) {
        flushMark_ = input_.storedLines();
        flushPending_ = true;
    }
}

// Where the stop finds the planner's head move, for the executing-line report (stopExec).
void Firmware::noteStop() {
    stopHadMove_ = planner_.executing(stopTag_, stopDoneMm_, stopLengthMm_);
    stopNoted_ = true;
}

void Firmware::stopMotion() {
    noteStop();
    planner_.abort(); // ends a feed hold as well
    hold_ = HoldNone;
    moving_ = false;
    phase_ = 0;
    for (uint8_t i = 0; i < 3; ++i)
        velQ_[i] = 0;
    publishSetpoints();
    if (mode_ == Mode::Capture)
        setSetpoint(modeColumn_, capture_.base());
    if (mode_ == Mode::Autotune)
        setSetpoint(modeColumn_, tune_.center());
    if (mode_ != Mode::Run) {
        failText_ = "stopped";
        modeFailed_ = true;
        mode_ = Mode::Run;
    }
    tickMode_ = Mode::Run;
    stopReported_ = false;
}

void Firmware::setSetpoint(uint8_t c, float counts) {
    sp_[c] = counts;
    spQ_[c] = toQ(counts);
}

void Firmware::publishSetpoints() {
    for (uint8_t i = 0; i < 3; ++i)
        sp_[i] = static_cast<float>(spQ_[i]) * (1.0f / static_cast<float>(Pid::kSetpointOne));
}

// One column's set point for the Cartesian set point cart_: drop = H − sqrt(L² − (x−cx)² − (y−cy)²) − z
// (thesis eq. 5.8–5.10, portable::columnDrop; with the firmware's zero effector offsets the same
// operations, so the same result); false where the link cannot reach. seedFixed: the root starts
// the column's fixed-point history (tickRun's samples; bit c of ikHist_ set where it could).
bool Firmware::columnIk(uint8_t c, int32_t& targetQ, bool seedFixed) {
    const portable::Column<float>& k = geometry_.column[c];
    const float dx = cart_[0] - (k.axisX - k.effectorOffsetX);
    const float dy = cart_[1] - (k.axisY - k.effectorOffsetY);
    const float radicand = k.linkMm * k.linkMm - (dx * dx + dy * dy);
    const uint8_t bit = static_cast<uint8_t>(1u << c);
    ikHist_ = static_cast<uint8_t>(ikHist_ & ~bit);
    if (!(radicand >= 0.0f))
        return false;
    const float root = sqrtf(radicand);
    const float drop = k.heightMm - root - cart_[2];
    targetQ = toQRaw(drop * countsQPerMm_[c]);
    if (seedFixed && (ikFixed_ & bit) != 0 && fik::seed(ikState_[c], root))
        ikHist_ = static_cast<uint8_t>(ikHist_ | bit);
    return true;
}

// Run mode: the planner's Cartesian set point through IK to the runners' set points.
//
// The architecture guide (../shared/guide/architecture.md) has the firmware do "kinematics at the
// servo rate ... IK evaluated at every control tick, so straight lines stay straight". With IK
// divider 1 that is what happens. The ATmega2560 cannot afford it at 1 kHz (soft float: the planner
// and three IK cost more than the tick's budget, docs/performance.md), so there the IK runs at a
// servo rate of 1 kHz / n and the set points go in straight steps between its samples (in counts,
// integers). The line stays straight to far below a count: the runners' path between two samples n
// ms apart is curved by the Jacobian's change over a few hundredths of a mm. The work for a sample
// is spread over the segment before it, one piece a tick: at phase 0 the planner advances by n
// ticks, at phase 1 it gives the Cartesian point, at phases 2..4 one column's IK each (squeezed
// into the last phase when n < 5; splitting a column's IK in two halves lowered the 99th
// percentile but not the worst tick, and raised the mean). The sample so computed is
// where the set points are at the end of the *next* segment, so the planner runs two segments
// ahead: when motion starts, the first segment holds (the planner starts from rest: it has moved
// ½·a·(n·dt)², 0.1 count at n = 8, 50 mm/s², 1 kHz) and the planner is advanced by 2n ticks; from
// then on every segment ends exactly on the IK of the planner's point for that tick, as with IK at
// every tick.
void Firmware::tickRun() {
    const uint8_t n = settings_.ikDivider;
    if (n <= 1) {
        tickRunEveryTick();
        return;
    }
    if (phase_ == 0) {
        if (!segmentStart(n))
            return; // holding: nothing to do
    } else if (!lastSegment_ && phase_ <= 4) {
        segmentWork(n);
    }
    phase_ = static_cast<uint8_t>(phase_ + 1);
    if (phase_ >= n) {
        phase_ = 0;
        for (uint8_t i = 0; i < 3; ++i) {
            velQ_[i] = segEndQ_[i] - spQ_[i];
            spQ_[i] = segEndQ_[i];
        }
        if (lastSegment_) {
            moving_ = false;
            lastSegment_ = false;
            for (uint8_t i = 0; i < 3; ++i)
                velQ_[i] = 0;
            publishSetpoints();
        }
    } else if (phase_ == 1) {
        for (uint8_t i = 0; i < 3; ++i) {
            spQ_[i] += stepQ_[i];
            velQ_[i] = stepQ_[i]; // the segment's velocity, the same for its ticks but the last
        }
    } else {
        for (uint8_t i = 0; i < 3; ++i)
            spQ_[i] += stepQ_[i];
    }
}

// IK divider 1: the planner and three IK every tick.
void Firmware::tickRunEveryTick() {
    const bool running = planner_.step(kDt, cart_);
    if (running || moving_) {
        int32_t target[3];
        bool ok = true;
        for (uint8_t i = 0; i < 3; ++i)
            ok = ok && columnIk(i, target[i]);
        if (ok) {
            for (uint8_t i = 0; i < 3; ++i) {
                velQ_[i] = running ? target[i] - spQ_[i] : 0;
                spQ_[i] = target[i];
            }
        } else if (!running) {
            for (uint8_t i = 0; i < 3; ++i)
                velQ_[i] = 0;
        }
        if (!running)
            publishSetpoints();
    }
    moving_ = running;
}

// Phase 0 of a segment (divider n > 1): the planner advances, this segment's steps are set.
// False when holding (no motion and none ready).
bool Firmware::segmentStart(uint8_t n) {
    bool running;
    if (!moving_) {
        if (!planner_.ready())
            return false;
        for (uint8_t i = 0; i < 3; ++i)
            segEndQ_[i] = spQ_[i];
        running = planner_.advance(kDt, static_cast<uint8_t>(2 * n));
        prevRunning_ = true;
        moving_ = true;
        ikHist_ = 0; // the roots of the last motion are no start for this one
    } else {
        for (uint8_t i = 0; i < 3; ++i)
            segEndQ_[i] = pendQ_[i];
        running = planner_.advance(kDt, n);
    }
    // The planner stopped at the previous segment's start: its end point is this segment's end.
    lastSegment_ = !running && !prevRunning_;
    prevRunning_ = running;
    // Steps of 1/n of the segment (a shift for n a power of two; the last tick lands exactly).
    const bool power2 = (n & (n - 1)) == 0;
    uint8_t shift = 0;
    while ((1u << shift) < n)
        ++shift;
    for (uint8_t i = 0; i < 3; ++i) {
        const int32_t d = segEndQ_[i] - spQ_[i];
        stepQ_[i] = power2 ? d >> shift : d / static_cast<int32_t>(n);
    }
    return true;
}

// Phases 1..4 (divider n > 1): the Cartesian point, then one column's IK per tick.
void Firmware::segmentWork(uint8_t n) {
    if (phase_ == 1) {
        planner_.position(cart_);
        // The point in Q16 mm for the fixed-point IK (beyond its range: the float IK this sample).
        bool inRange = true;
        for (uint8_t i = 0; i < 3; ++i)
            inRange = fik::toQ16(cart_[i], cartQ_[i]) && inRange;
        if (!inRange)
            ikHist_ = 0;
    }
    // One column's IK a tick: in fixed point from the root of its last sample where it has one
    // (fixed_ik.h, no float), else the float IK, whose root then starts the history.
    for (uint8_t c = 0; c < 3; ++c) {
        const uint8_t at = static_cast<uint8_t>(c + 2 < n ? c + 2 : n - 1);
        if (phase_ != at)
            continue;
        if ((ikHist_ & (1u << c)) != 0 && fik::columnDrop(ikQ_[c], ikState_[c], cartQ_, pendQ_[c]))
            continue;
        if (!columnIk(c, pendQ_[c], true))
            pendQ_[c] = segEndQ_[c]; // out of reach: this column holds (checkPath refused it before)
    }
}

// A mode the main loop started (its parameters are floats in counts) gets the tick's integer
// units once, here, and so do the settings it depends on: no float work is left per tick.
void Firmware::enterMode() {
    settleTicks_ = static_cast<uint16_t>(msToTicks(settings_.settleMs));
    switch (mode_) {
    case Mode::Run:
        break;
    case Mode::Homing:
        // (the settings of this G28: M1105 H, L)
        homing_.enter(settings_, countsQPerMm_, countsQPerMmTick_, msToTicks(homingBoundMs(settings_)));
        break;
    case Mode::Jog: {
        jog_.enter(hold_ != HoldNone, toQRaw(settings_.accelMmPerS2 * countsQPerMmTick_[modeColumn_] * kDt));
        break;
    }
    case Mode::Capture:
        // The main loop set the stepped set point and the base to return to.
        spQ_[modeColumn_] = toQ(sp_[modeColumn_]);
        capture_.enter(toQ(capture_.base()));
        break;
    case Mode::Autotune:
        break;
    }
}

// A feed hold or resume byte (docs/protocol.md, "Feed hold"). Run mode: the planner's clock slows
// down (Planner::hold). A single-runner jog (M1104) decelerates at M1105 A. Homing, a step
// capture and an autotune are not held: they finish, and the hold then holds the queue.
void Firmware::feedRequest() {
    const uint8_t r = feedRequest_;
    feedRequest_ = 0;
    if (r == portable::protocol::kFeedHoldByte) {
        if (hold_ != HoldNone)
            return;
        planner_.hold();
        holdWait_ = 0;
        hold_ = alarm_ != Alarm::None || !enabled_ ? HoldHeld : HoldStopping; // nothing can move
    } else {
        planner_.resume();
        hold_ = HoldNone;
        resumedNote_ = true;
    }
}

// While a hold is stopping: is the motion at rest yet?
void Firmware::checkHeld() {
    if (mode_ == Mode::Jog) {
        if (jog_.stopped())
            hold_ = HoldHeld;
        return;
    }
    if (mode_ != Mode::Run)
        return; // homing, capture, autotune: not held, they finish first
    if (!moving_ && phase_ == 0 && !planner_.ready()) {
        hold_ = HoldHeld;
        return;
    }
    if (!planner_.held())
        return;
    // IK divider n > 1: the set points run two segments behind the planner (tickRun).
    const uint8_t n = settings_.ikDivider;
    if (n <= 1 || ++holdWait_ > 2 * n)
        hold_ = HoldHeld;
}

// The tick's columns as homing.h reads and moves them.
struct Firmware::HomingColumns {
    Firmware& f;
    int32_t& spQ(uint8_t i) const { return f.spQ_[i]; }
    int32_t& velQ(uint8_t i) const { return f.velQ_[i]; }
    int32_t& pos(uint8_t i) const { return f.pos_[i]; }
    int32_t& zero(uint8_t i) const { return f.zero_[i]; }
    int32_t& lastPos(uint8_t i) const { return f.lastPos_[i]; }
    Pid& pid(uint8_t i) const { return f.pid_[i]; }
    bool open(uint8_t i) const { return f.switchOpen_[i]; }
};

void Firmware::tickHoming() {
    const HomingColumns c = {*this};
    int8_t column = -1;
    const auto rest = [this] { return settledTicks_ >= settleTicks_ || stillTicks_ >= kRestTicks; };
    switch (homing_.tick(c, ticks_, rest, column)) {
    case Homing::Step::Running:
        return;
    case Homing::Step::Homed:
        homed_ = true;
        mode_ = Mode::Run;
        modeDone_ = true;
        return;
    case Homing::Step::TimedOut:
        raiseAlarm(Alarm::Homing, DELTA_FW_FLASH("homing timed out"), column, true);
        return;
    case Homing::Step::SwitchStuck:
        raiseAlarm(Alarm::Homing, DELTA_FW_FLASH("switch stays open (stuck, or broken wire)"), column, true);
        return;
    case Homing::Step::NoMotion:
        raiseAlarm(Alarm::Homing, DELTA_FW_FLASH("homing saw no encoder motion"), column, true);
        return;
    }
}

void Firmware::tickJog() {
    const uint8_t c = modeColumn_;
    if (jog_.tick(spQ_[c], velQ_[c], hold_ != HoldNone) &&
        (settledTicks_ >= settleTicks_ || stillTicks_ >= kRestTicks)) {
        mode_ = Mode::Run;
        modeDone_ = true;
    }
}

void Firmware::tickCapture() {
    if (capture_.returning() && (settledTicks_ >= settleTicks_ || stillTicks_ >= kRestTicks)) {
        mode_ = Mode::Run;
        modeDone_ = true;
    }
}

void Firmware::tickAutotune() {
    const uint8_t c = modeColumn_;
    const int32_t p = pos_[c];
    const RelayTune::Step step =
        tune_.tick(p, ticks_, settings_.maxFollowingCounts, msToTicks(portable::protocol::kAutotuneLimitMs));
    if (step == RelayTune::Step::Running)
        return;
    setSetpoint(c, tune_.center());
    mode_ = Mode::Run;
    if (step == RelayTune::Step::Done) {
        pid_[c].reset(p, 0.0f);
        modeDone_ = true;
        return;
    }
    failText_ = step == RelayTune::Step::Diverged ? "oscillation beyond the following-error limit"
                                                  : "no oscillation within 60 s";
    modeFailed_ = true;
}

// controlTick's pieces: inline, defined and called only here, so that the tick keeps the code and
// cycles of one function (tools/mega-tick-cycles).
// The tick's inputs: the counts (pos_, moved bits for the stall check, still ticks) and the
// debounced switches (open for two consecutive ticks); the open switches (bit c: column c).
inline uint8_t Firmware::tickInputs() {
    // The counts and switches in one HAL call (one critical section and one port read on the Mega).
    int32_t count[3];
    uint8_t rawOpen;
    hal_.readColumns(count, rawOpen);
    uint8_t moved = 0; // bit i: column i's count changed (a running bit: the AVR shifts one place a cycle)
    for (uint8_t i = 0, bit = 1; i < 3; ++i, bit = static_cast<uint8_t>(bit << 1)) {
        const int32_t p = count[i] - zero_[i];
        pos_[i] = p;
        if (p != lastPos_[i])
            moved = static_cast<uint8_t>(moved | bit);
        lastPos_[i] = p;
    }
    const bool still = moved == 0;
    stall_.moved(moved);
    // Debounce: open for two consecutive ticks (open now and at the last tick).
    const uint8_t open = static_cast<uint8_t>(rawOpen & switchRawLast_);
    switchRawLast_ = rawOpen;
    switchOpen_[0] = (open & 1) != 0;
    switchOpen_[1] = (open & 2) != 0;
    switchOpen_[2] = (open & 4) != 0;
    stillTicks_ = still ? static_cast<uint16_t>(stillTicks_ < 0xFFFF ? stillTicks_ + 1 : stillTicks_) : 0;
    return open;
}

// The mode's step of the set points (a mode's entry first; a mode that ended publishes sp_).
inline void Firmware::tickMode() {
    if (mode_ != tickMode_)
        enterMode();
    const Mode ran = mode_;
    switch (mode_) {
    case Mode::Run:
        if (moving_ || phase_ != 0 || planner_.ready() || settings_.ikDivider <= 1)
            tickRun(); // (holding with the divider: tickRun would return at once)
        break;
    case Mode::Homing:
        tickHoming();
        break;
    case Mode::Jog:
        tickJog();
        break;
    case Mode::Capture:
        tickCapture();
        break;
    case Mode::Autotune:
        tickAutotune();
        break;
    }
    if (ran != Mode::Run && mode_ == Mode::Run)
        publishSetpoints(); // a mode ended: the main loop reads sp_ next (syncFromTick)
    tickMode_ = mode_;
}

// Safety: an open switch outside homing (the tick asks only then; a runner going down off its
// switch in a jog is fine) raises the LIMIT alarm; true when it did.
inline bool Firmware::limitTripped() {
    for (uint8_t i = 0; i < 3; ++i) {
        if (!switchOpen_[i])
            continue;
        if (mode_ == Mode::Jog && i == modeColumn_ && jog_.up())
            continue;
        raiseAlarm(Alarm::Limit, DELTA_FW_FLASH("limit switch open (hit, or broken wire)"), static_cast<int8_t>(i),
                   true);
        return true;
    }
    return false;
}

inline bool Firmware::tickPid(int16_t duty[3], int32_t toleranceQ4, bool& within) {
    // PID per column; its error (1/16 count) also feeds the following-error and tolerance checks,
    // in integers (the AVR has no FPU).
    const Mode mode = mode_;
    const bool relay = mode == Mode::Autotune;
    const int32_t followingQ4 = followingQ4_;
    within = true;
    // The column the relay drives or the capture steps (0xFF: none), one compare a column.
    const uint8_t special = relay || mode == Mode::Capture ? modeColumn_ : 0xFF;
    // In position at a standstill: Run mode with the set points standing (at rest, a dwell, a feed
    // hold once held). A runner within M1106 T of its set point whose count has not changed for
    // kInPositionTicks has stuck: its drive goes off and its PID rests (integral and output 0) until
    // the error leaves T or the set points move. It stays put on its own static friction: gravity
    // pulls a runner with m·g·r = 0.25 kg · 9.81 · 6.37 mm = 0.016 N·m, its break-away friction is
    // 0.45 N·m in the gearbox alone (core/plant: thesis prototype; a real gear motor holds likewise).
    // Without this the integral winds up against that break-away friction until the runner slips
    // past the set point and sticks again: a 2-5 count hunt at every standstill.
    for (uint8_t i = 0; i < 3; ++i) {
        if (relay && i == special) {
            duty[i] = tune_.duty();
            within = false;
            continue;
        }
        duty[i] = pid_[i].update(spQ_[i], pos_[i], velQ_[i]);
        const int32_t e = pid_[i].lastErrorQ4();
        const int32_t magnitude = e < 0 ? -e : e;
        // A captured step is an intended jump of the set point: its size is allowed on top.
        int32_t allowedQ4 = followingQ4;
        if (i == special)
            allowedQ4 =
                (settings_.maxFollowingCounts + (capture_.step() < 0 ? -capture_.step() : capture_.step())) * 16;
        if (magnitude > allowedQ4) {
            raiseAlarm(Alarm::Following,
                       DELTA_FW_FLASH("following error over the limit (stalled motor or dead encoder)"),
                       static_cast<int8_t>(i), true);
            return false;
        }
        if (magnitude > toleranceQ4)
            within = false;
    }
    return true;
}

// A step capture's sample every R ticks, and the step back once the samples are taken.
inline void Firmware::tickCaptureSample() {
    const uint8_t c = modeColumn_;
    if (capture_.sample(hal_, spQ_[c], pos_[c], duty_[c])) {
        spQ_[c] = capture_.baseQ(); // step back (not sampled); done once settled again
        settledTicks_ = 0;
        stillTicks_ = 0;
    }
}

void Firmware::controlTick() {
    ticks_ = ticks_ + 1;
    if (ticksSincePoll_ < 0xFFFF)
        ticksSincePoll_ = static_cast<uint16_t>(ticksSincePoll_ + 1);
    if (ticksSincePoll_ > kWatchdogTicks)
        raiseAlarm(Alarm::Watchdog, DELTA_FW_FLASH("main loop stalled"), -1, true);
    if (estopRequest_) {
        estopRequest_ = false;
        raiseAlarm(Alarm::Estop, DELTA_FW_FLASH("emergency stop (M112)"), -1, false);
    }
    const uint8_t open = tickInputs();
    if (quickStopRequest_) {
        quickStopRequest_ = false;
        stopMotion();
    }
    if (feedRequest_ != 0)
        feedRequest();
    if (alarm_ != Alarm::None || !enabled_) {
        for (uint8_t i = 0; i < 3; ++i)
            duty_[i] = 0;
        hal_.setMotorDuties(duty_);
        settledTicks_ = 0;
        if (trace_.due())
            trace_.take(pos_, spQ_);
        return;
    }

    tickMode();
    if (trace_.due()) // the counts of this tick, the set points its PID works to
        trace_.take(pos_, spQ_);
    if (hold_ == HoldStopping)
        checkHeld();
    if (alarm_ != Alarm::None)
        return;

    if (open != 0 && mode_ != Mode::Homing && (homed_ || mode_ == Mode::Jog) && limitTripped())
        return;
    const Mode mode = mode_;
    const int32_t toleranceQ4 = toleranceQ4_;
    bool within = true;
    int16_t duty[3];
    if (!tickPid(duty, toleranceQ4, within))
        return;
    if (__builtin_expect(mode == Mode::Run && ((!moving_ && phase_ == 0) || hold_ == HoldHeld), 0))
        holdInPosition(duty, toleranceQ4); // a standstill (above)
    for (uint8_t i = 0; i < 3; ++i)
        duty_[i] = duty[i];
    hal_.setMotorDuties(duty);
    // A runner driven hard without a count (safety.h): jammed, its motor off, or its encoder dead.
    const int8_t stalled =
        stall_.tick(duty, pid_, toleranceQ4, spQ_, pos_, tickMode_ == Mode::Run, cart_[2], settings_.minZMm);
    if (stalled >= 0) {
        raiseAlarm(Alarm::Stall, DELTA_FW_FLASH("no encoder motion under drive"), stalled, true);
        return;
    }
    settledTicks_ = within ? static_cast<uint16_t>(settledTicks_ < 0xFFFF ? settledTicks_ + 1 : settledTicks_) : 0;

    if (mode_ == Mode::Capture && !capture_.returning())
        tickCaptureSample();
}

// At a standstill (controlTick, after the PID): a runner in position gets duty 0 and its PID rests;
// the others keep the PID's duty, counting the ticks they rest within T. A standstill that did not
// continue from the last tick starts the count afresh.
void Firmware::holdInPosition(int16_t duty[3], int32_t toleranceQ4) {
    const uint32_t now = ticks_;
    if (now != standstillTick_ + 1)
        inPosition_[0] = inPosition_[1] = inPosition_[2] = 0;
    standstillTick_ = now;
    for (uint8_t i = 0; i < 3; ++i) {
        const int32_t e = pid_[i].lastErrorQ4();
        if (pos_[i] != restPos_[i] || e > toleranceQ4 || e < -toleranceQ4) {
            inPosition_[i] = 0; // moved, or pushed out of position: the PID, from rest if it was
            restPos_[i] = pos_[i];
        } else if (inPosition_[i] < kInPositionTicks) {
            ++inPosition_[i];
        } else {
            pid_[i].rest(pos_[i], e);
            duty[i] = 0;
        }
    }
}

bool Firmware::motionDone() const {
    if (!planner_.idle() || moving_ || mode_ != Mode::Run)
        return false;
    if (!enabled_)
        return true;
    return settledTicks_ >= msToTicks(settings_.settleMs) || stillTicks_ >= kStallTicks;
}

// ---------------------------------------------------------------- main loop

void Firmware::sendOk() {
    out_.begin()
        .str("ok N")
        .num(framer_.lastLine())
        .str(" P")
        .num(planner_.freeSlots())
        .str(" B")
        .num(commandSlotsFree())
        .end();
    if (pendingStrong_) {
        pendingStrong_ = false;
        out_.setCrc(pendingStrongValue_);
        framer_.setStrong(pendingStrongValue_);
    }
}

void Firmware::error(const char* a, const char* b, const char* c) {
    out_.begin().str(portable::protocol::kError).str(a);
    if (b)
        out_.str(b);
    if (c)
        out_.str(c);
    out_.end();
}

void Firmware::enableMotors() {
    Critical cs(hal_);
    if (enabled_)
        return;
    for (uint8_t i = 0; i < 3; ++i) {
        pos_[i] = hal_.encoderCount(i) - zero_[i];
        sp_[i] = static_cast<float>(pos_[i]);
        spQ_[i] = countsToQ(pos_[i]);
        velQ_[i] = 0;
        pid_[i].reset(pos_[i], 0.0f); // bumpless: from rest, no stored integral
    }
    stall_.reset();
    settledTicks_ = 0;
    enabled_ = true;
    hal_.setMotorsEnabled(true);
}

void Firmware::syncFromTick() {
    // After homing, a jog, a stop or a geometry change: the Cartesian set point from the runners'
    // set points (forward kinematics), and the planner restarted there.
    Critical cs(hal_);
    if (homed_) {
        float drop[3];
        for (uint8_t i = 0; i < 3; ++i)
            drop[i] = sp_[i] / settings_.column[i].countsPerMm;
        portable::ForwardSolver<float> fk(geometry_);
        float x, y, z;
        if (fk.solve(drop, x, y, z)) {
            cart_[0] = x;
            cart_[1] = y;
            cart_[2] = z;
        }
    }
    planner_.reset(cart_);
    moving_ = false;
    phase_ = 0;
    for (uint8_t i = 0; i < 3; ++i)
        logical_[i] = cart_[i] + offset_[i];
}

void Firmware::answerFrame(const Frame& f) {
    switch (f.status) {
    case FrameStatus::Empty:
        break;
    case FrameStatus::Duplicate:
        sendOk();
        break;
    case FrameStatus::Refused:
        out_.begin().str(portable::protocol::kError).str(f.error);
        if (input_.fault() == LineFault::ControlByte)
            out_.chr(' ').escapedByte(input_.badByte());
        out_.str(", Last Line: ").num(framer_.lastLine()).end();
        if (f.resend)
            out_.begin().str(portable::protocol::kResend).num(framer_.lastLine() + 1).end();
        sendOk();
        break;
    case FrameStatus::Accepted:
        break;
    }
}

void Firmware::receive() {
    // The line is assembled straight into the next free command slot: it stays the same slot while
    // execute() frees others (head + count does not change), and no byte is read while none is free.
    // Every line read gets one answer: its ok (or Error and ok) when it ran or was refused.
    while (cmdCount_ < kCommandSlots && out_.free() >= 200) {
        Entry& e = cmd_[(cmdHead_ + cmdCount_) % kCommandSlots];
        const LineInput::Got got = input_.read(hal_, e.text);
        if (got == LineInput::Got::Nothing)
            return;
        if (got == LineInput::Got::Lost) {
            answerFrame(framer_.process(e.text, 0, LineFault::Lost));
            continue;
        }
        const Frame f = framer_.process(e.text, input_.length(), input_.fault());
        if (f.status == FrameStatus::Accepted) {
            if (f.command != e.text) // the framing (N<n> ...) stripped from the front
                memmove(e.text, f.command, strlen(f.command) + 1);
            e.index = input_.index();
            ++cmdCount_;
        } else {
            answerFrame(f);
        }
        input_.lineDone();
    }
}

void Firmware::execute() {
    // A feed hold holds the command queue as well: nothing after the moves already planned runs
    // (no gripper, no dwell, no setting) until the resume.
    while (wait_ == Wait::None && cmdCount_ > 0 && out_.free() >= 200 && hold_ == HoldNone) {
        Entry& e = cmd_[cmdHead_];
        // M1108 S1 and S0 themselves are not counted (nor an S1 that restarts a running count)
        bool counted = jobCounting_;
        Exec r;
        Words w;
        if (e.index < flushBelow_) {
            r = Exec::Refused; // flushed by a stop or an alarm: consumed, not run
        } else {
            const ParseResult pr = parseWords(e.text, w);
            if (pr.error != ParseError::None) {
                out_.begin()
                    .str(portable::protocol::kError)
                    .str("malformed command \"")
                    .escaped(e.text)
                    .str("\": ")
                    .str(parseErrorText(pr.error));
                if (pr.letter)
                    out_.str(" at '").escapedByte(static_cast<uint8_t>(pr.letter)).chr('\'');
                out_.end();
                r = Exec::Refused;
            } else if (halted_ &&
                       !(w.letter == 'M' && (w.code == portable::protocol::mcode::kHaltOnRefusal || w.code == 110 ||
                                             w.code == portable::protocol::mcode::kJobLineCount))) {
                out_.begin().str(portable::protocol::kError).str("skipped after a refused line (M1107)").end();
                r = Exec::Refused;
            } else {
                r = run(w, e.text);
                counted =
                    counted && !(w.letter == 'M' && w.code == portable::protocol::mcode::kJobLineCount && w.has('S'));
            }
            if (r == Exec::Refused && haltOnRefusal_)
                halted_ = true;
        }
        if (r == Exec::Retry) {
            // It waits (for the moves before it to end, or for a planner slot): busy from 2 s on,
            // as during a blocking command, or a host takes the silence for a lost link.
            if (!headRetrying_) {
                headRetrying_ = true;
                nextBusyTick_ = ticks_ + msToTicks(portable::protocol::kBusyIntervalMs);
            }
            // (With the set points standing, what it waits for is the motion before it to be done.)
            if (!settleOverdue(w.letter, w.code))
                return;
            r = Exec::Refused;
            if (haltOnRefusal_)
                halted_ = true;
        }
        headRetrying_ = false;
        if (r != Exec::Refused) {
            hal_.onLineExecuted(e.text);
            if (counted && jobCounting_)
                ++jobLines_;
        }
        cmdHead_ = static_cast<uint8_t>((cmdHead_ + 1) % kCommandSlots);
        --cmdCount_;
        if (r != Exec::Started)
            sendOk();
    }
}

void Firmware::finishWait(bool ok) {
    (void)ok;
    wait_ = Wait::None;
    sendOk();
}

// The set points stand (what a motion wait's settle bound counts from): Run mode with nothing
// planned or playing, a jog's ramp at its target, a capture's step back taken.
bool Firmware::setpointsStanding() {
    switch (mode_) {
    case Mode::Run:
        return planner_.idle() && !moving_ && phase_ == 0;
    case Mode::Jog: {
        Critical c(hal_);
        return spQ_[modeColumn_] == jog_.targetQ();
    }
    case Mode::Capture:
        return capture_.returning();
    default:
        return false;
    }
}

// A motion wait (M400, M1104, M1101's return, and a command waiting for the motion before it to
// be done: G4, M1104, ...) is bounded by what it waits for: the motion's own time (the planner's
// moves, the jog's ramp, the capture's T; a feed hold stops that clock), then the settle, every
// runner within T for S (M1106) or all of them still for 1 s, within S + kSettleAllowanceMs of
// the set points standing. A runner that hunts outside T on its friction never gives either: past
// the bound, at a poll that finds a runner outside T, the wait ends with an error naming the
// command and the runner furthest out, and a jog or capture still waiting is ended where its set
// points stand. True when it did (the caller answers the command).
bool Firmware::settleOverdue(char letter, int32_t code) {
    const uint32_t stood = ticks_ - standingSince_;
    if (stood <= msToTicks(settings_.settleMs + kSettleAllowanceMs))
        return false;
    int32_t worst = 0;
    uint8_t column = 0;
    {
        Critical c(hal_);
        if (mode_ != Mode::Run && mode_ != Mode::Jog && mode_ != Mode::Capture)
            return false; // (the tick ended the jog or capture meanwhile: its own answer follows)
        for (uint8_t i = 0; i < 3; ++i) {
            const int32_t e = ((spQ_[i] + Pid::kSetpointOne / 2) >> 12) - pos_[i];
            if ((e < 0 ? -e : e) > (worst < 0 ? -worst : worst)) {
                worst = e;
                column = i;
            }
        }
        if ((worst < 0 ? -worst : worst) <= settings_.toleranceCounts)
            return false; // every runner within T just now: it may still settle
        if (mode_ != Mode::Run) {
            modeDone_ = false;
            mode_ = Mode::Run;
            publishSetpoints();
        }
    }
    out_.begin()
        .str(portable::protocol::kError)
        .chr(letter)
        .num(code)
        .str(DELTA_FW_FLASH(": not settled: runner "))
        .chr(static_cast<char>('A' + column))
        .chr(' ')
        .num(worst)
        .str(DELTA_FW_FLASH(" counts from its set point (T "))
        .num(settings_.toleranceCounts)
        .str(DELTA_FW_FLASH(") "))
        .fixed(static_cast<float>(stood) / static_cast<float>(Hal::kControlRateHz), 1)
        .str(DELTA_FW_FLASH(" s after the set points stood"))
        .end();
    return true;
}

void Firmware::serviceWait() {
    if (breakRequest_) {
        breakRequest_ = false;
        if (wait_ == Wait::Dwell || wait_ == Wait::Motion) {
            out_.begin().str("echo:wait cancelled (M108)").end();
            finishWait(true);
            return;
        }
    }
    const Wait w = wait_;
    if (w == Wait::Homing || w == Wait::Jog || w == Wait::Capture || w == Wait::Autotune) {
        serviceModeWait(w);
        return;
    }
    switch (w) {
    case Wait::Dwell:
        if (holdShown_)
            return; // held: the time left waits in waitUntilTick_ (reportHold)
        if (static_cast<int32_t>(ticks_ - waitUntilTick_) >= 0)
            finishWait(true);
        return;
    case Wait::Motion:
        serviceMotionWait();
        return;
    case Wait::Report:
        while (out_.free() >= 200) {
            if (!reportLine(reportIndex_)) {
                finishWait(true);
                return;
            }
            ++reportIndex_;
        }
        return;
    default:
        return;
    }
}

// A wait for the tick's homing, jog, capture or autotune: its failure, its end (then the capture's
// report or the autotune's result).
void Firmware::serviceModeWait(Wait w) {
    if (modeFailed_) {
        modeFailed_ = false;
        modeDone_ = false;
        static const char* const kNames[] = {"",     "", "", "G28", DELTA_PROTOCOL_M_JOG, DELTA_PROTOCOL_M_STEP_CAPTURE,
                                             "M303", ""};
        error(kNames[static_cast<uint8_t>(w)], " failed: ", failText_);
        syncFromTick();
        finishWait(false);
        return;
    }
    if (!modeDone_) {
        if ((w == Wait::Jog || w == Wait::Capture) &&
            settleOverdue('M',
                          w == Wait::Jog ? portable::protocol::mcode::kJog : portable::protocol::mcode::kStepCapture)) {
            syncFromTick();
            finishWait(false);
        }
        return;
    }
    modeDone_ = false;
    syncFromTick();
    if (w == Wait::Capture) {
        startReport(Report::Capture, 0, static_cast<uint16_t>(capture_.count() + 2));
        return;
    }
    if (w == Wait::Autotune)
        reportAutotune();
    finishWait(true);
}

// M400: done when the motion is (said so if it
// stands outside tolerance), failed in an alarm or when the runners do not settle in time.
void Firmware::serviceMotionWait() {
    if (alarm_ != Alarm::None) {
        error("M400: alarm ", portable::protocol::alarmCode(alarm_));
        finishWait(false);
        return;
    }
    if (motionDone()) {
        if (enabled_ && settledTicks_ < msToTicks(settings_.settleMs)) {
            out_.begin()
                .str("echo:motion stalled outside tolerance: A ")
                .num(static_cast<int32_t>(sp_[0]) - pos_[0])
                .str(" B ")
                .num(static_cast<int32_t>(sp_[1]) - pos_[1])
                .str(" C ")
                .num(static_cast<int32_t>(sp_[2]) - pos_[2])
                .end();
        }
        finishWait(true);
    } else if (settleOverdue('M', 400)) {
        finishWait(false);
    }
}

// The autotune's result (Ziegler-Nichols from the relay's oscillation), applied with M303 U1.
void Firmware::reportAutotune() {
    const RelayTune::Result r = tune_.result(kDt);
    out_.begin()
        .str("echo:autotune C")
        .num(modeColumn_)
        .str(" Ku:")
        .fixed(r.ku, 4)
        .str(" Tu:")
        .fixed(r.tuS, 4)
        .str(" amplitude:")
        .fixed(r.amplitude, 1)
        .end();
    out_.begin()
        .str("echo:autotune suggests M301 C")
        .num(modeColumn_)
        .str(" P")
        .fixed(r.kp, 4)
        .str(" I")
        .fixed(r.ki, 4)
        .str(" D")
        .fixed(r.kd, 4)
        .str(applyTune_ ? " (applied)" : "")
        .end();
    if (applyTune_) {
        ColumnSettings& cs = settings_.column[modeColumn_];
        cs.kp = r.kp;
        cs.ki = r.ki;
        cs.kd = r.kd;
        Critical c(hal_);
        applySettings();
    }
}

// Before the first G28 (and after an alarm) no one knows where the effector is: the Cartesian part
// is reported as unknown ('?'), never as a made-up 0; the counts from power-up are real and shown.
void Firmware::reportPosition() {
    out_.begin();
    if (homed_)
        out_.str("X:")
            .fixed(cart_[0] + offset_[0], 2)
            .str(" Y:")
            .fixed(cart_[1] + offset_[1], 2)
            .str(" Z:")
            .fixed(cart_[2] + offset_[2], 2);
    else
        out_.str(DELTA_FW_FLASH(DELTA_PROTOCOL_POSITION_UNKNOWN));
    out_.str(" Count A:").num(pos_[0]).str(" B:").num(pos_[1]).str(" C:").num(pos_[2]).end();
    // A standing alarm goes with every position report, so a host that connects later (or missed
    // the alarm's own line) shows the robot's real state.
    const Alarm a = alarm_;
    if (a != Alarm::None) {
        out_.begin()
            .str(DELTA_FW_FLASH(DELTA_PROTOCOL_ALARM_STANDING))
            .str(portable::protocol::alarmCode(a))
            .chr(' ')
            .str(alarmText_);
        if (alarmColumn_ >= 0)
            out_.str(" on column ").chr(static_cast<char>('A' + alarmColumn_));
        out_.end();
    }
}

void Firmware::reportTuneSample() {
    int32_t p;
    uint32_t t;
    bool high;
    {
        Critical cs(hal_);
        p = pos_[modeColumn_];
        t = ticks_ - tune_.startTick();
        high = tune_.high();
    }
    const int16_t duty = tune_.duty(high);
    const uint32_t ms = Hal::kControlRateHz == 1000u
                            ? t
                            : static_cast<uint32_t>(static_cast<uint64_t>(t) * 1000u / Hal::kControlRateHz);
    out_.begin()
        .str("echo:autotune sample C")
        .num(modeColumn_)
        .str(" T")
        .num(static_cast<int32_t>(ms))
        .str(" P")
        .num(p)
        .str(" O")
        .num(duty)
        .end();
}

// echo:resumed for a resume the tick took, echo:hold once a hold is at rest, each followed by a
// position report (where it stopped, where it goes on from: a host showing M154's once-a-second
// reports would show a stale place); a dwell's timer stands still in between. 200 bytes free: the
// note, the report (and a standing alarm's line), as the periodic report asks.
void Firmware::reportHold(bool held) {
    if (resumedNote_ && out_.free() >= 200) {
        resumedNote_ = false;
        out_.begin().str(DELTA_FW_FLASH(DELTA_PROTOCOL_RESUMED)).end();
        reportPosition();
        if (jobCounting_)
            execEvent_ = DELTA_FW_FLASH(DELTA_PROTOCOL_EXEC_RESUMED);
        if (holdShown_) {
            holdShown_ = false;
            if (wait_ == Wait::Dwell)
                waitUntilTick_ += ticks_;
        }
    }
    if (held && hold_ == HoldHeld && !holdShown_ && !resumedNote_ && out_.free() >= 200) {
        holdShown_ = true;
        out_.begin().str(DELTA_FW_FLASH(DELTA_PROTOCOL_HELD)).end();
        reportPosition();
        if (jobCounting_)
            execEvent_ = DELTA_FW_FLASH(DELTA_PROTOCOL_EXEC_HELD);
        if (wait_ == Wait::Dwell)
            waitUntilTick_ -= ticks_;
    }
}

void Firmware::poll() {
    hal_.watchdogKick();
    ticksSincePoll_ = 0;
    if (!alarmReported_) {
        alarmReported_ = true;
        const char* code = portable::protocol::alarmCode(alarm_);
        out_.begin().str("Error:ALARM:").str(code).chr(' ').str(alarmText_);
        if (alarmColumn_ >= 0)
            out_.str(" on column ").chr(static_cast<char>('A' + alarmColumn_));
        out_.end();
        out_.begin().str("//action:alarm ").str(code).end();
        stopExec(DELTA_FW_FLASH(DELTA_PROTOCOL_EXEC_ALARM));
        syncFromTick();
    }
    if (holdShown_ && hold_ == HoldNone && !resumedNote_) {
        holdShown_ = false; // a stop or an alarm ended the hold (a held dwell is finished below)
        if (wait_ == Wait::Dwell)
            waitUntilTick_ += ticks_;
    }
    if (!stopReported_) {
        stopReported_ = true;
        out_.begin().str("//action:cancel").end();
        stopExec(DELTA_FW_FLASH(DELTA_PROTOCOL_EXEC_STOPPED));
        syncFromTick();
        if (wait_ == Wait::Motion || wait_ == Wait::Dwell)
            finishWait(true);
    }
    if (flushPending_) {
        Critical cs(hal_);
        flushPending_ = false;
        flushBelow_ = flushMark_;
    }
    reportHold(false); // a resume before the oks of the lines it lets run
    receive();
    if (!setpointsStanding())
        standingSince_ = ticks_;
    if (wait_ != Wait::None)
        serviceWait();
    execute();
    reportHold(true); // a hold after the ok of a command it let finish (G28)
    // Busy while a command blocks, a command waits to start (G4 after long moves), or a feed hold
    // keeps received lines from running (a host's reply timeout must not take the silence for a
    // lost line).
    const bool heldBack = (hold_ != HoldNone || headRetrying_) && cmdCount_ > 0;
    if (((wait_ != Wait::None && wait_ != Wait::Report) || heldBack) &&
        static_cast<int32_t>(ticks_ - nextBusyTick_) >= 0) {
        nextBusyTick_ = ticks_ + msToTicks(portable::protocol::kBusyIntervalMs);
        out_.begin().str(portable::protocol::kBusy).end();
    }
    // (A full output drops a sample; its successors carry their own time.)
    if (wait_ == Wait::Autotune && tune_.sampleDue(ticks_) && out_.free() >= 64)
        reportTuneSample();
    if (autoReportS_ > 0 && static_cast<int32_t>(ticks_ - nextAutoReportTick_) >= 0 && out_.free() >= 200) {
        nextAutoReportTick_ = ticks_ + static_cast<uint32_t>(autoReportS_) * Hal::kControlRateHz;
        reportPosition();
    }
    // Hold queued moves back briefly so the look-ahead sees the next corner.
    if (!planner_.idle() && (planner_.count() >= Planner::kSlots / 2 || cmdCount_ == 0 || wait_ != Wait::None ||
                             ticks_ - lastAppendTick_ > msToTicks(20))) {
        Critical cs(hal_);
        planner_.release();
    }
    reportExec();
    trace_.send(out_, hal_); // after the answers, in the room they leave
    out_.flush(hal_);
}

// A stop (quick stop or alarm) as the tick noted it: the report stays at that line (with the part
// of it done) until the next count starts (M1108 S1): the lines taken after it never ran, and a
// line that runs after the stop (M410 itself, M999) is no continuation of the job. Its event
// report goes out now (or when there is room).
void Firmware::stopExec(const FlashText* event) {
    if (!stopNoted_)
        return;
    stopNoted_ = false;
    if (!jobCounting_)
        return;
    if (execFrozen_) {
        // stopped already (an alarm, then M410): the line stays the one it was
    } else if (stopHadMove_) {
        execFrozenLine_ = stopTag_; // 0: a move from before the count (nothing of the job ran)
        const float f = stopLengthMm_ > 0 ? stopDoneMm_ / stopLengthMm_ : 0.0f;
        execFrozenPerMille_ = stopTag_ == 0 ? 0 : static_cast<uint16_t>(f >= 0.999f ? 999 : (f > 0 ? f * 1000.0f : 0));
    } else {
        execFrozenLine_ = jobLines_;
        execFrozenPerMille_ = wait_ != Wait::None && wait_ != Wait::Report ? 0 : portable::protocol::kExecDone;
    }
    execFrozen_ = true;
    execEvent_ = event;
    reportExec();
}

// The line executing now and the part of it done (protocol.h, kExecReport).
void Firmware::execNow(uint32_t& line, uint16_t& perMille) {
    if (execFrozen_) {
        line = execFrozenLine_;
        perMille = execFrozenPerMille_;
        return;
    }
    uint32_t tag = 0;
    float done = 0, length = 0;
    bool any;
    {
        Critical cs(hal_);
        any = planner_.executing(tag, done, length);
    }
    if (any) {
        line = tag;
        const float f = tag != 0 && length > 0 ? done / length : 0.0f;
        perMille = static_cast<uint16_t>(f >= 0.999f ? 999 : (f > 0 ? f * 1000.0f : 0));
        return;
    }
    line = jobLines_;
    perMille = wait_ != Wait::None && wait_ != Wait::Report ? 0 : portable::protocol::kExecDone;
}

// An event's report when there is room for it; else, while a job line count runs, the periodic one
// when it is due and J or P changed, and only with the room the command answers keep (receive(),
// execute(): 200 bytes) left after it.
void Firmware::reportExec() {
    if (!jobCounting_) {
        execEvent_ = nullptr;
        return;
    }
    const FlashText* event = execEvent_;
    if (event ? out_.free() < 64 : (static_cast<int32_t>(ticks_ - execDueTick_) < 0 || out_.free() < 240))
        return;
    if (!event && stopNoted_)
        return; // a stop the tick just made: its own report first (stopExec)
    uint32_t line;
    uint16_t perMille;
    execNow(line, perMille);
    execDueTick_ = ticks_ + msToTicks(portable::protocol::kExecReportMs);
    if (!event && line == execLine_ && perMille == execPerMille_)
        return;
    execEvent_ = nullptr;
    execLine_ = line;
    execPerMille_ = perMille;
    out_.begin()
        .str(DELTA_FW_FLASH(DELTA_PROTOCOL_EXEC_REPORT))
        .num(jobTag_)
        .str(" J")
        .num(static_cast<int32_t>(line))
        .str(" P")
        .num(perMille);
    if (event)
        out_.chr(' ').str(event);
    out_.end();
}

} // namespace fw
} // namespace delta
