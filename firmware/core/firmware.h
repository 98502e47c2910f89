// The portable firmware core: serial protocol, command queue, planner, PID per column, homing, safety, reports.
//
// A board owns one Firmware and calls onRxByte() from its serial RX interrupt, controlTick() from
// its control timer at Hal::kControlRateHz, and poll() from its main loop (see firmware/hal/hal.h).
// The wire protocol is docs/protocol.md. C++14 (Debian's avr-gcc 5.4), no heap, no exceptions.
#pragma once

#include <stdint.h>

#include "core/portable/command_rules.h"
#include "core/portable/delta_kinematics.h"
#include "core/portable/protocol.h"
#include "firmware/core/autotune.h"
#include "firmware/core/capture.h"
#include "firmware/core/fixed_ik.h"
#include "firmware/core/homing.h"
#include "firmware/core/inlining.h"
#include "firmware/core/jog.h"
#include "firmware/core/line_framer.h"
#include "firmware/core/line_input.h"
#include "firmware/core/output.h"
#include "firmware/core/pid.h"
#include "firmware/core/planner.h"
#include "firmware/core/ring_buffer.h"
#include "firmware/core/safety.h"
#include "firmware/core/settings.h"
#include "firmware/core/text.h"
#include "firmware/core/trace.h"
#include "firmware/hal/hal.h"

namespace delta {
namespace fw {

// Buffer sizes are per board (the Mega sets smaller ones in its CMakeLists.txt; the receive
// ring's is in line_input.h); the host and the Due have RAM to spare.
#ifndef DELTA_FW_COMMAND_SLOTS
#define DELTA_FW_COMMAND_SLOTS 4
#endif

constexpr const char* kFirmwareVersion = "0.1.0";

using portable::protocol::Alarm;

// Control ticks in a duration (the tick rate is a board constant, 1 kHz unless a board lowers it).
// (No division when the rate is a whole number of kHz: the AVR has no divider, and the tick uses this.)
constexpr uint32_t msToTicks(uint32_t ms) {
    return Hal::kControlRateHz % 1000u == 0 ? ms * (Hal::kControlRateHz / 1000u) : ms * Hal::kControlRateHz / 1000u;
}

class Firmware {
public:
    static constexpr uint8_t kCommandSlots = DELTA_FW_COMMAND_SLOTS;
    static constexpr uint16_t kRxBufferBytes = LineInput::kRingBytes; // usable bytes of the receive ring
    static constexpr uint16_t kCaptureSamples = StepCapture::kSamples;
    static constexpr uint16_t kWatchdogTicks = 2 * Hal::kControlRateHz; // main loop silent 2 s → WATCHDOG alarm

    // What the control tick is doing.
    enum class Mode : uint8_t { Run, Homing, Jog, Capture, Autotune };

    explicit Firmware(Hal& hal);

    void begin();                // load settings, print banner (main loop, before the tick starts)
    void onRxByte(uint8_t byte); // serial RX ISR: emergency parser + ring buffer
    void controlTick();          // control timer ISR at Hal::kControlRateHz
    void poll();                 // main loop: parse lines, plan, report, write output

    // Read-only views for tests and boards.
    Mode mode() const { return mode_; }
    Alarm alarm() const { return alarm_; }
    bool homed() const { return homed_; }
    bool motorsEnabled() const { return enabled_; }
    bool motionDone() const;
    int32_t position(uint8_t column) const { return pos_[column]; }                             // counts from home
    float setpoint(uint8_t column) const { return static_cast<float>(spQ_[column]) / 4096.0f; } // counts
    int16_t duty(uint8_t column) const { return duty_[column]; }
    float commanded(uint8_t axis) const { return cart_[axis]; } // machine X/Y/Z of the set point [mm]
    const Settings& settings() const { return settings_; }
    uint32_t ticks() const { return ticks_; }
    bool strongFraming() const { return framer_.strong(); }
    uint8_t commandSlotsFree() const { return static_cast<uint8_t>(kCommandSlots - cmdCount_); }

private:
#if defined(__GNUC__)
    __attribute__((noinline)) // out of controlTick's moving path (tools/mega-tick-cycles)
#endif
    void
    holdInPosition(int16_t duty[3], int32_t toleranceQ4);
    enum class Exec : uint8_t { Done, Retry, Started, Refused };
    enum class Wait : uint8_t { None, Dwell, Motion, Homing, Jog, Capture, Autotune, Report };
    enum : uint8_t { HoldNone = 0, HoldStopping, HoldHeld }; // hold_
    enum class Report : uint8_t { Settings, M115, Capture };

    struct Entry {
        char text[portable::protocol::kMaxLineBytes + 1];
        uint32_t index; // which received line it was (for flushes)
    };

    // main loop
    void receive();
    void answerFrame(const Frame& f);
    void execute();
    Exec run(const Words& w, const char* text);
    Exec refuseWords(const Words& w, const portable::rules::Refusal& refused);
    Exec refuseUnknown(const Words& w);
    Exec runG(const Words& w);
    Exec runM(const Words& w);
    // commands.cpp: one handler per command code, the words it takes stated beside it
    Exec dwell(const Words& w);
    Exec millimetres(const Words& w);
    Exec home(const Words& w);
    Exec absoluteMode(const Words& w);
    Exec relativeMode(const Words& w);
    Exec setPosition(const Words& w);
    Exec motorsOn(const Words& w);
    Exec motorsOff(const Words& w);
    Exec temperatures(const Words& w);
    Exec actedOnArrival(const Words& w);
    Exec lineNumber(const Words& w);
    Exec positionReport(const Words& w);
    Exec capabilities(const Words& w);
    Exec endstops(const Words& w);
    Exec autoReport(const Words& w);
    Exec servo(const Words& w);
    Exec pidGains(const Words& w);
    Exec autotune(const Words& w);
    Exec waitForMoves(const Words& w);
    Exec storeSettings(const Words& w);
    Exec loadSettings(const Words& w);
    Exec factorySettings(const Words& w);
    Exec settingsReport(const Words& w);
    Exec geometrySettings(const Words& w);
    Exec clearAlarm(const Words& w);
    Exec strongFraming(const Words& w);
    Exec stepCapture(const Words& w);
    Exec jog(const Words& w);
    Exec motionLimits(const Words& w);
    Exec positionLimits(const Words& w);
    Exec haltOnRefusal(const Words& w);
    Exec jobLineCount(const Words& w);
    Exec traceSamples(const Words& w);
    // the handlers' common steps
    bool idleRun() const; // nothing moves and no mode runs: a command that changes the machine may start
    bool refuseInAlarm();
    bool switchValue(const Words& w, const char* command, bool& on);
    Exec startWait(Wait wait);
    Exec startReport(Report report, uint16_t first, uint16_t end);
    void startMode(Mode mode);
    void takeSettings();
    void serviceWait();
    void serviceModeWait(Wait w);
    void serviceMotionWait();
    void reportAutotune();
    void sendOk();
    void error(const char* a, const char* b = nullptr, const char* c = nullptr);
    bool refuseMotion();
    void applySettings();
    bool loadStored(Settings& s); // the stored settings (an older version's upgraded); false: none valid
    void reportPosition();
    bool reportLine(uint16_t i);
    void reportCapabilityLine(uint16_t i);
    void reportCaptureLine(uint16_t i);
    void reportSettingsLine(uint16_t i);
    void reportPidLine(uint8_t column);
    void reportLimitsLine(bool motion);
    void finishWait(bool ok);
    bool setpointsStanding();
    bool settleOverdue(char letter, int32_t code);
    bool checkPath(const float from[3], const float to[3]);
    Exec moveTo(const Words& w, bool rapid);
    Exec columnSelect(const Words& w, uint8_t& column);
    void enableMotors();
    void syncFromTick();

    // control tick
    // text: a DELTA_FW_FLASH text (flash_text.h); column -1: none.
    void raiseAlarm(Alarm a, const FlashText* text, int8_t column, bool markFlush);
    void stopMotion();
    // controlTick's pieces, folded into it (the tick keeps the code of one function)
    DELTA_FW_ALWAYS_INLINE inline uint8_t tickInputs();
    DELTA_FW_ALWAYS_INLINE inline void tickMode();
    DELTA_FW_ALWAYS_INLINE inline bool limitTripped();
    DELTA_FW_ALWAYS_INLINE inline bool tickPid(int16_t duty[3], int32_t toleranceQ4, bool& within);
    DELTA_FW_ALWAYS_INLINE inline void tickCaptureSample();
    void tickRun();
    // tickRun's pieces that do not run every tick, out of line (the per-tick path stays short).
    DELTA_FW_NOINLINE void tickRunEveryTick();
    DELTA_FW_NOINLINE bool segmentStart(uint8_t n);
    DELTA_FW_NOINLINE void segmentWork(uint8_t n);
    DELTA_FW_NOINLINE void feedRequest();
    DELTA_FW_NOINLINE void checkHeld();
    void reportHold(bool held);
    DELTA_FW_NOINLINE void noteStop(); // tick: where a stop finds the executing move
    void stopExec(const FlashText* event);
    void execNow(uint32_t& line, uint16_t& perMille);
    void reportExec();
    struct HomingColumns; // homing.h's view of the tick's columns (firmware.cpp)
    void tickHoming();
    void tickJog();
    void tickCapture();
    void tickAutotune();
    void reportTuneSample();
    void enterMode();
    void setSetpoint(uint8_t c, float counts);
    void publishSetpoints();
    bool columnIk(uint8_t c, int32_t& targetQ, bool seedFixed = false);

    Hal& hal_;
    // The control tick's most used state first: the AVR reaches the first 64 bytes of the object
    // with one displacement load or store each (beyond that, the pointer is moved first).
    // ticks_ .. homed_ are shared between the ISRs and the main loop (volatile, as below).
    volatile uint32_t ticks_ = 0;
    volatile uint16_t ticksSincePoll_ = 0;
    volatile bool estopRequest_ = false, quickStopRequest_ = false, breakRequest_ = false;
    // Feed hold (docs/protocol.md, "Feed hold"): the RX interrupt's request (kFeedHoldByte or
    // kResumeByte, 0: none) for the tick, and the hold's state the tick keeps: HoldStopping from
    // the hold byte until the motion is at rest, then HoldHeld; HoldNone once resumed or stopped.
    volatile uint8_t feedRequest_ = 0;
    volatile uint8_t hold_ = 0;
    volatile Alarm alarm_ = Alarm::None;
    volatile Mode mode_ = Mode::Run;
    volatile bool enabled_ = false;
    volatile bool homed_ = false;
    Mode tickMode_ = Mode::Run; // the mode the tick ran last (a change is a mode entry)
    bool moving_ = false;
    uint8_t phase_ = 0;         // tick within the segment, 0..n-1 (tickRun)
    uint8_t switchRawLast_ = 0; // the switches read open at the last tick (bit c: column c)
    bool switchOpen_[3] = {false, false, false};
    uint16_t settledTicks_ = 0; // consecutive ticks with every runner within tolerance
    uint16_t stillTicks_ = 0;   // consecutive ticks with no encoder moving
    // In position at a standstill (controlTick, holdInPosition): ticks each runner has rested within
    // T (kInPositionTicks: in position, drive off), whether the last tick was a standstill.
    uint8_t inPosition_[3] = {0, 0, 0};
    int32_t restPos_[3] = {0, 0, 0};            // the count each runner has rested at since
    uint32_t standstillTick_ = 0;               // the last standstill tick
    int32_t toleranceQ4_ = 0, followingQ4_ = 0; // M1106 T and E in 1/16 count (applySettings, M1106)
    int32_t zero_[3] = {0, 0, 0};
    int32_t pos_[3] = {0, 0, 0};
    int32_t lastPos_[3] = {0, 0, 0};
    StallGuard stall_; // its counter and moved bits at offsets 62, 63 (the tick touches them every tick)
    Settings settings_;
    portable::Geometry<float> geometry_;
    float countsQPerMm_[3] = {0, 0, 0};     // countsPerMm · 4096 (set points in 1/4096 count)
    float countsQPerMmTick_[3] = {0, 0, 0}; // the same times the tick period: a speed [mm/s] to a step
    // The servo-rate IK samples in fixed point (fixed_ik.h, tickRun): each column's constants and
    // the root of its last sample; bit c of ikFixed_: column c's geometry fits the fixed path, of
    // ikHist_: its root is from the previous sample (cleared when a motion starts or the settings change).
    fik::Column ikQ_[3] = {};
    fik::State ikState_[3] = {};
    int32_t cartQ_[3] = {0, 0, 0}; // cart_ in Q16 mm at the current sample
    uint8_t ikFixed_ = 0, ikHist_ = 0;
    Pid pid_[3];
    Planner planner_;
    LineInput input_; // the receive ring and the line assembly (line_input.h)
    Output out_;
    LineFramer framer_;
    EmergencyParser emergency_;

    // command buffer (main loop): a line is assembled in the next free slot
    Entry cmd_[kCommandSlots];
    uint8_t cmdHead_ = 0, cmdCount_ = 0;
    uint32_t flushBelow_ = 0; // received lines with a smaller index are consumed without running

    // modal state (main loop)
    bool absolute_ = true;
    float feedMmPerS_ = 10.0f;
    float offset_[3] = {0, 0, 0};  // logical = machine + offset (G92)
    float logical_[3] = {0, 0, 0}; // end of the last queued move, logical coordinates
    uint16_t autoReportS_ = 0;
    uint32_t nextAutoReportTick_ = 0;
    bool pendingStrong_ = false, pendingStrongValue_ = false;
    bool haltOnRefusal_ = false, halted_ = false; // M1107: after a refused line, skip the rest
    bool jobCounting_ = false;                    // M1108: lines executed since M1108 S1, until M1108 S0 or M110
    uint16_t jobTag_ = 0;
    uint32_t jobLines_ = 0;

    // blocking command (main loop)
    Wait wait_ = Wait::None;
    Report report_ = Report::M115;
    uint16_t reportIndex_ = 0, reportEnd_ = 0;
    uint16_t reportCrc_ = 0;
    uint32_t waitUntilTick_ = 0;
    uint32_t nextBusyTick_ = 0;
    uint32_t standingSince_ = 0; // the last tick the main loop saw the set points move (settleOverdue)
    bool headRetrying_ = false;  // the command at the head of the buffer is waiting to start (Exec::Retry)
    bool applyTune_ = false;

    // shared between the ISRs and the main loop
    volatile uint32_t flushMark_ = 0;
    volatile bool flushPending_ = false;
    volatile bool stopReported_ = true; // main loop printed //action:cancel for the last stop
    volatile bool alarmReported_ = true;
    const FlashText* volatile alarmText_ = nullptr; // set with alarm_
    volatile int8_t alarmColumn_ = -1;
    volatile bool modeDone_ = false; // the tick finished the homing/jog/capture/autotune
    volatile bool modeFailed_ = false;
    const char* volatile failText_ = "";

    // control tick state (its most used members are at the front of the object, after hal_)
    // Set points: the tick works in integers, 1/4096 count (Q12, Pid::kSetpointOne), with their
    // velocity per tick for the feed-forward. sp_ is the main loop's view in counts: the tick
    // publishes it whenever it comes to rest (motion done or stopped, a mode ended), and the main
    // loop's writes to it are taken over when a mode starts (enterMode) or by setSetpoint.
    float sp_[3] = {0, 0, 0};
    int32_t spQ_[3] = {0, 0, 0};
    int32_t velQ_[3] = {0, 0, 0};
    int16_t duty_[3] = {0, 0, 0};
    float cart_[3] = {0, 0, 0};
    // IK divider n > 1 (firmware.cpp, tickRun): the set points move in straight steps between IK
    // samples n ticks apart; the work of the next sample is spread over the ticks of the current
    // segment (planner, Cartesian point, one column's IK per tick).
    bool prevRunning_ = false;       // the planner ran at the previous segment's start
    bool lastSegment_ = false;       // this segment ends the motion (nothing is computed in it)
    int32_t segEndQ_[3] = {0, 0, 0}; // set points at the end of this segment
    int32_t pendQ_[3] = {0, 0, 0};   // set points at the end of the next one (being computed)
    int32_t stepQ_[3] = {0, 0, 0};   // per-tick step of this segment
    uint16_t settleTicks_ = 0;       // settings_.settleMs in ticks, taken at a mode's entry
    uint32_t lastAppendTick_ = 0;

    // feed hold: the tick's ticks since the planner's clock stood still (the divider's pipeline),
    // the main loop's "echo:hold printed for this hold" (a dwell's time left is then in
    // waitUntilTick_), and the tick's note that a resume is to be reported
    uint8_t holdWait_ = 0;
    bool holdShown_ = false;
    volatile bool resumedNote_ = false;

    // homing
    Homing homing_; // G28 (homing.h)

    // jog, capture, autotune (configured by the main loop before the tick's mode changes)
    uint8_t modeColumn_ = 0;
    Jog jog_;             // M1104 (jog.h)
    StepCapture capture_; // M1101 (capture.h)
    RelayTune tune_;      // M303 (autotune.h)

    // The executing-line report (protocol.h, kExecReport; main loop): when the next periodic one
    // is due and what the last one said; an event whose report waits for room in the output; the
    // line a stop froze the report at, until the next count starts (M1108 S1). The tick
    // notes where a quick stop or an alarm found the planner's head move (noteStop), before it
    // drops the queue. (Last in the object: the tick's members keep their places.)
    uint32_t execDueTick_ = 0, execLine_ = 0, execFrozenLine_ = 0;
    uint16_t execPerMille_ = 0xFFFF, execFrozenPerMille_ = 0;
    bool execFrozen_ = false;
    const FlashText* execEvent_ = nullptr;
    volatile bool stopNoted_ = false, stopHadMove_ = false;
    uint32_t stopTag_ = 0;
    float stopDoneMm_ = 0, stopLengthMm_ = 0;

    // The trace (M1109, trace.h): sampled by the tick, written by the main loop.
    Trace trace_;
};

} // namespace fw
} // namespace delta
