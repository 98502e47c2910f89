// The single-runner jog (M1104): one runner ramps toward its target at the jog's speed; a feed
// hold ramps that speed down at M1105 A (and a resume back up), a jog started under a hold waits
// for the resume. The main loop starts it (start, in counts); the control tick takes the tick's
// units at the mode's entry (enter) and steps the runner's set point every tick (tick).
#pragma once

#include <stdint.h>

#include "firmware/core/setpoint_units.h"

namespace delta {
namespace fw {

class Jog {
public:
    // target [counts], step: the speed in counts a tick, its sign the direction.
    void start(float target, float step) {
        target_ = target;
        step_ = step;
    }
    // Control tick, at the mode's entry: held, a feed hold stands; accQ: the speed's change a tick.
    void enter(bool held, int32_t accQ) {
        targetQ_ = toQ(target_);
        stepQ_ = toQ(step_ < 0 ? -step_ : step_);
        nowQ_ = held ? 0 : stepQ_; // a jog started under a hold waits for the resume
        accQ_ = accQ > 0 ? accQ : 1;
    }
    // Control tick: the runner's set point and its step toward the target; true once there.
    bool tick(int32_t& spQ, int32_t& velQ, bool held) {
        if (held) {
            nowQ_ = nowQ_ > accQ_ ? nowQ_ - accQ_ : 0;
        } else if (nowQ_ != stepQ_) {
            nowQ_ = nowQ_ + accQ_ < stepQ_ ? nowQ_ + accQ_ : stepQ_;
        }
        return rampToward(spQ, velQ, targetQ_, nowQ_);
    }
    bool stopped() const { return nowQ_ == 0; } // held to a standstill
    bool up() const { return step_ > 0; }       // going up (toward the switch)
    int32_t targetQ() const { return targetQ_; }

private:
    float target_ = 0, step_ = 0;
    int32_t targetQ_ = 0, stepQ_ = 0;
    int32_t nowQ_ = 0, accQ_ = 0; // the jog's step now (a feed hold ramps it) and its change a tick
};

} // namespace fw
} // namespace delta
