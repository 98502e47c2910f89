// Homing (G28): the runners go up together to their switches (each waits at its own for the
// others: thesis §6.3, the links must never fold below the effector), back off, go up again
// slowly and zero their counts at the switch (drop 0), then park at the back-off below it.
//
// Phases: Clear (a runner resting on its switch first moves down off it), FastUp, BackOff, SlowUp
// (the switch zeroes the count), Park. The main loop starts it (start); the control tick takes
// its integer units at the mode's entry (enter) and steps it every tick (tick). A homing that
// does not finish within homingBoundMs (settings.h) times out.
#pragma once

#include <stdint.h>

#include "firmware/core/inlining.h"
#include "firmware/core/pid.h"
#include "firmware/core/setpoint_units.h"
#include "firmware/core/settings.h"

namespace delta {
namespace fw {

class Homing {
public:
    enum class Step : uint8_t { Running, Homed, TimedOut, SwitchStuck, NoMotion };
    // The control tick's columns the homing reads and moves are the Firmware's members, reached
    // through a Columns c with, for column i: c.spQ(i) its set point (1/4096 count), c.velQ(i) its
    // step a tick (the PID's feed-forward), c.pos(i) its count from home, c.zero(i) the encoder
    // count at drop 0, c.lastPos(i) the count at the last tick, c.pid(i), c.open(i) its debounced
    // switch (references; inlined, they are the tick's own loads and stores off its object pointer).

    // Main loop (G28): the counts now are where a stuck switch is measured from.
    void start(const int32_t pos[3], uint32_t now);
    // Control tick, at the mode's entry: the settings of this G28 in the tick's units.
    void enter(const Settings& s, const float countsQPerMm[3], const float countsQPerMmTick[3], uint32_t timeoutTicks);
    // Control tick: the set points' step. rest(): the runners settled or still (a park or back-off
    // ends at rest; asked only then). A failure names its column (-1: none) in column.
    template <class Columns, class Rest>
    DELTA_FW_ALWAYS_INLINE inline Step tick(const Columns& c, uint32_t now, Rest rest, int8_t& column);

private:
    enum class Phase : uint8_t { Clear, FastUp, BackOff, SlowUp, Park };
    template <class Columns> DELTA_FW_ALWAYS_INLINE inline Step clear(const Columns& c, int8_t& column);
    template <class Columns> DELTA_FW_ALWAYS_INLINE inline void up(const Columns& c);
    template <class Columns, class Rest>
    DELTA_FW_ALWAYS_INLINE inline Step settle(const Columns& c, Rest rest, int8_t& column);

    Phase phase_ = Phase::Clear;
    uint8_t mask_ = 0; // bit c: column c at its switch in this phase
    uint32_t startTick_ = 0;
    float ref_[3] = {0, 0, 0};                            // the counts at the G28
    int32_t refQ_[3] = {0, 0, 0};                         // the phase's reference set points
    int32_t fastQ_[3] = {0, 0, 0}, slowQ_[3] = {0, 0, 0}; // steps per tick
    int32_t leadQ_ = 0, backoffQ_[3] = {0, 0, 0};
    uint32_t timeoutTicks_ = 0;
};

// The steps: inline (called only from Firmware::tickHoming), so that the tick's homing path keeps
// the cycles of one function, its columns at the Firmware's offsets (tools/mega-tick-cycles, homing).

template <class Columns> inline Homing::Step Homing::clear(const Columns& c, int8_t& column) {
    // A runner resting on its switch first moves down off it; a switch that stays open over
    // twice the back-off is stuck or has a broken wire (NC: a broken wire reads pressed).
    bool allClear = true;
    for (uint8_t i = 0; i < 3; ++i) {
        c.velQ(i) = 0;
        if (!c.open(i))
            continue;
        allClear = false;
        const int32_t limit = 2 * backoffQ_[i];
        if (countsToQ(c.pos(i)) - refQ_[i] > limit) {
            column = static_cast<int8_t>(i);
            return Step::SwitchStuck;
        }
        rampToward(c.spQ(i), c.velQ(i), refQ_[i] + 2 * limit, slowQ_[i]);
    }
    if (allClear) {
        phase_ = Phase::FastUp;
        mask_ = 0;
    }
    return Step::Running;
}

template <class Columns> inline void Homing::up(const Columns& c) {
    // All runners go up together; each stops at its switch and waits for the others.
    const bool slowPhase = phase_ == Phase::SlowUp;
    for (uint8_t i = 0; i < 3; ++i) {
        const uint8_t bit = static_cast<uint8_t>(1u << i);
        if (mask_ & bit)
            continue;
        if (c.open(i)) {
            mask_ = static_cast<uint8_t>(mask_ | bit);
            c.velQ(i) = 0;
            if (slowPhase) {
                // The switch is drop 0: zero the count here, bumplessly for the PID.
                c.pid(i).shiftInput(-c.pos(i));
                c.zero(i) += c.pos(i);
                c.pos(i) = 0;
                c.lastPos(i) = 0;
            }
            c.spQ(i) = countsToQ(c.pos(i));
            continue;
        }
        const int32_t step = slowPhase ? slowQ_[i] : fastQ_[i];
        c.spQ(i) -= step;
        const int32_t at = countsToQ(c.pos(i));
        if (at - c.spQ(i) > leadQ_)
            c.spQ(i) = at - leadQ_;
        c.velQ(i) = -step;
    }
    if (mask_ == 7) {
        phase_ = slowPhase ? Phase::Park : Phase::BackOff;
        for (uint8_t i = 0; i < 3; ++i)
            refQ_[i] = slowPhase ? backoffQ_[i] : countsToQ(c.pos(i)) + backoffQ_[i];
    }
}

// Back off the switches (then up again slowly), or park at drop 0 + back-off (then homed).
template <class Columns, class Rest> inline Homing::Step Homing::settle(const Columns& c, Rest rest, int8_t& column) {
    bool arrived = true;
    for (uint8_t i = 0; i < 3; ++i) {
        if (!rampToward(c.spQ(i), c.velQ(i), refQ_[i], fastQ_[i]))
            arrived = false;
        if (c.open(i))
            arrived = false;
    }
    if (!arrived || !rest())
        return Step::Running;
    if (phase_ == Phase::Park)
        return Step::Homed;
    // Each encoder must have seen the runner leave its switch, an eighth of the back-off at least
    // (a dead encoder, or a runner that did not move, would be zeroed at the wrong place; with the
    // thesis' weak gains a rough runner sticks some 3 mm short of the 5 mm, so not much more can be asked).
    for (uint8_t i = 0; i < 3; ++i) {
        if (countsToQ(c.pos(i)) - (refQ_[i] - backoffQ_[i]) < backoffQ_[i] / 8) {
            column = static_cast<int8_t>(i);
            return Step::NoMotion;
        }
    }
    phase_ = Phase::SlowUp;
    mask_ = 0;
    return Step::Running;
}

template <class Columns, class Rest>
inline Homing::Step Homing::tick(const Columns& c, uint32_t now, Rest rest, int8_t& column) {
    if (now - startTick_ > timeoutTicks_) {
        // The column that has not reached its switch (going up), else none.
        column = -1;
        if (phase_ == Phase::FastUp || phase_ == Phase::SlowUp)
            for (uint8_t i = 0; i < 3 && column < 0; ++i)
                if ((mask_ & (1u << i)) == 0)
                    column = static_cast<int8_t>(i);
        return Step::TimedOut;
    }
    switch (phase_) {
    case Phase::Clear:
        return clear(c, column);
    case Phase::FastUp:
    case Phase::SlowUp:
        up(c);
        return Step::Running;
    case Phase::BackOff:
    case Phase::Park:
        return settle(c, rest, column);
    }
    return Step::Running;
}

} // namespace fw
} // namespace delta
