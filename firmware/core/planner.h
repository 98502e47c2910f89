// Queue of straight Cartesian moves with trapezoidal speed and junction look-ahead; sampled every control tick.
//
// The main loop appends moves (inside the board's critical section) and re-plans the queue; the
// control tick samples the head move's position. The move being executed is locked: only the
// moves behind it are re-planned. The planning rules (junction speed, trapezoid, re-plan) are
// core/portable/motion_plan.h's, shared with the host's job time estimate.
#pragma once

#include <stdint.h>

namespace delta {
namespace fw {

#ifndef DELTA_FW_PLANNER_SLOTS
#define DELTA_FW_PLANNER_SLOTS 8
#endif

class Planner {
public:
    static constexpr uint8_t kSlots = DELTA_FW_PLANNER_SLOTS;

    // Empties the queue; the next move starts at position.
    void reset(const float position[3]);

    // Main loop, interrupts off. Appends a move from the end of the queue to target at up to
    // speed [mm/s] with accel [mm/s²]; false when the queue is full. A zero-length move adds nothing.
    // tag: the caller's number for the move (the firmware's job line), given back by executing().
    bool append(const float target[3], float speedMmPerS, float accelMmPerS2, float junctionDeviationMm,
                uint32_t tag = 0);

    // Main loop: lets the tick start the queued moves (held back briefly so look-ahead sees a corner).
    void release() { released_ = true; }

    // Control tick: advances by one tick of tickS and writes the commanded position; false when no
    // move runs. The same as advance(tickS, 1) and then position(), the latter only when a move ran.
    bool step(float tickS, float out[3]);

    // Control tick, in two pieces for a tick that cannot afford both at once: advance() moves the
    // time on by `ticks` ticks of tickS (false when no move runs any more: the last one ended, or
    // none was started);
    // position() gives the point reached at the last advance() (the end of the last move once
    // it ended). position() reads only a copy of the move, so appends in between do not matter.
    bool advance(float tickS, uint8_t ticks);
    void position(float out[3]) const;
    // A move runs, or a released one is waiting to start at the next advance().
    bool ready() const { return active_ || (count_ > 0 && released_); }

    // Control tick: drops every move at once (quick stop); position stays where step() left it.
    // The feed hold ends with it (the queue it held is gone).
    void abort();

    // Feed hold by time scaling (control tick). The planner's clock runs at k·dt instead of dt,
    // k = min(1, u / v(τ)), where v(τ) is the planned path speed at the planner's time τ and u the
    // hold's own speed: from the planned speed at the hold it falls at the executing move's
    // acceleration to 0 (then the clock stands still: held), and after resume() it rises at the
    // same rate until it meets the plan (k = 1 again). The path itself is untouched: the point
    // follows the same trapezoids, no farther than u0²/2a after the hold, and resume goes on from
    // there. Across move boundaries as well; a hold with no move running holds at once (queued
    // moves wait), and a plan that comes to rest before u does holds where it rests.
    void hold();
    void resume();
    // The hold brought the planner's clock to a stop (or nothing runs while a hold is on).
    bool held() const { return scale_ == Scale::Held; }
    bool holding() const { return scale_ == Scale::Stopping || scale_ == Scale::Held; }

    // The move being executed, or the next to start: its tag, the distance of it done at the last
    // advance() and its length [mm]; false when the queue is empty (main loop: interrupts off).
    bool executing(uint32_t& tag, float& doneMm, float& lengthMm) const;

    uint8_t freeSlots() const { return static_cast<uint8_t>(kSlots - count_); }
    uint8_t count() const { return count_; }
    bool idle() const { return count_ == 0; }
    const float* endPosition() const { return end_; }

private:
    struct Move {
        float start[3], unit[3];
        float lengthMm, accel;
        float vNominal, vEntryMax, vEntry, vExit;
        float vCruise, dAccel, dCruise, tAccel, tCruise, total; // profile
    };
    enum class Scale : uint8_t { None, Stopping, Held, Starting };
    void replan();
    static float speedAt(const Move& m, float t);
    void scaledTime(float dt);
    uint8_t index(uint8_t k) const { return static_cast<uint8_t>((head_ + k) % kSlots); }

    Move moves_[kSlots];
    float end_[3] = {0, 0, 0};
    volatile uint8_t head_ = 0, count_ = 0;
    volatile bool active_ = false; // the head move is being executed (locked)
    volatile bool released_ = false;
    float t_ = 0;  // time into the head move [s]: t0_ + ticksInMove_ · tick
    float t0_ = 0; // the head move's time at its first tick (carried from the last)
    uint32_t ticksInMove_ = 0;
    float posStart_[3] = {0, 0, 0}, posUnit_[3] = {0, 0, 0}, posS_ = 0; // the point of the last advance()
    Scale scale_ = Scale::None;                                         // feed hold (hold(), resume())
    float holdSpeed_ = 0;                                               // the hold's path speed u [mm/s]
    // append()'s tags, beside the moves (a Move stays 64 bytes, its index a shift on the AVR) and
    // last (the tick's members keep their places).
    uint32_t tags_[kSlots] = {};
};

} // namespace fw
} // namespace delta
