// Trapezoidal look-ahead planner for straight Cartesian moves (sampled by the control tick).
#include "firmware/core/planner.h"

#include "core/portable/motion_plan.h"

namespace delta {
namespace fw {

void Planner::reset(const float position[3]) {
    count_ = 0;
    active_ = false;
    released_ = false;
    t_ = 0;
    for (int i = 0; i < 3; ++i) {
        end_[i] = position[i];
        posStart_[i] = position[i];
        posUnit_[i] = 0;
    }
    posS_ = 0;
    // A hold stays on over a reset (homing ends with one), but nothing runs after it.
    if (scale_ == Scale::Stopping)
        scale_ = Scale::Held;
    else if (scale_ == Scale::Starting)
        scale_ = Scale::None;
    holdSpeed_ = 0;
}

bool Planner::append(const float target[3], float speedMmPerS, float accelMmPerS2, float junctionDeviationMm,
                     uint32_t tag) {
    if (count_ >= kSlots)
        return false;
    Move& m = moves_[index(count_)];
    const Move* prev = count_ > 0 ? &moves_[index(static_cast<uint8_t>(count_ - 1))] : nullptr;
    if (!portable::plan::setUp(m, prev, end_, target, speedMmPerS, accelMmPerS2, junctionDeviationMm))
        return true;
    tags_[index(count_)] = tag;
    for (int i = 0; i < 3; ++i)
        end_[i] = target[i];
    count_ = static_cast<uint8_t>(count_ + 1);
    replan();
    return true;
}

void Planner::replan() {
    portable::plan::replan<Move>([this](uint8_t k) -> Move& { return moves_[index(k)]; }, count_, active_);
}

bool Planner::step(float tickS, float out[3]) {
    const bool wasActive = active_;
    const bool running = advance(tickS, 1);
    if (running || wasActive)
        position(out);
    return running;
}

bool Planner::advance(float tickS, uint8_t ticks) {
    if (!active_) {
        if (count_ == 0 || !released_)
            return false;
        active_ = true;
        t_ = 0;
        t0_ = 0;
        ticksInMove_ = 0;
    }
    // The time into the move from whole ticks, not summed step by step: a float sum of 1 ms
    // steps drifts by milliseconds over a long move, and differently for other step sizes.
    if (scale_ == Scale::None) {
        ticksInMove_ += ticks;
        t_ = t0_ + static_cast<float>(ticksInMove_) * tickS;
    } else {
        scaledTime(static_cast<float>(ticks) * tickS);
    }
    while (t_ >= moves_[head_].total) {
        const Move& done = moves_[head_];
        t_ -= done.total;
        t0_ = t_; // the next move's clock starts at the time carried over
        ticksInMove_ = 0;
        if (count_ == 1) {
            for (int i = 0; i < 3; ++i) {
                posStart_[i] = done.start[i];
                posUnit_[i] = done.unit[i];
            }
            posS_ = done.lengthMm;
            head_ = static_cast<uint8_t>((head_ + 1) % kSlots);
            if (scale_ != Scale::None) { // the plan came to rest first: held there
                scale_ = scale_ == Scale::Starting ? Scale::None : Scale::Held;
                holdSpeed_ = 0;
            }
            count_ = 0;
            active_ = false;
            released_ = false;
            t_ = 0;
            return false;
        }
        head_ = static_cast<uint8_t>((head_ + 1) % kSlots);
        count_ = static_cast<uint8_t>(count_ - 1);
    }
    const Move& m = moves_[head_];
    float s;
    const float t = t_;
    if (t < m.tAccel) {
        s = m.vEntry * t + 0.5f * m.accel * t * t;
    } else if (t < m.tAccel + m.tCruise) {
        s = m.dAccel + m.vCruise * (t - m.tAccel);
    } else {
        const float td = t - m.tAccel - m.tCruise;
        s = m.dAccel + m.dCruise + m.vCruise * td - 0.5f * m.accel * td * td;
    }
    if (s > m.lengthMm)
        s = m.lengthMm;
    for (int i = 0; i < 3; ++i) {
        posStart_[i] = m.start[i];
        posUnit_[i] = m.unit[i];
    }
    posS_ = s;
    return true;
}

void Planner::position(float out[3]) const {
    for (int i = 0; i < 3; ++i)
        out[i] = posStart_[i] + posUnit_[i] * posS_;
}

bool Planner::executing(uint32_t& tag, float& doneMm, float& lengthMm) const {
    if (count_ == 0)
        return false;
    const Move& m = moves_[head_];
    tag = tags_[head_];
    lengthMm = m.lengthMm;
    doneMm = active_ ? posS_ : 0.0f;
    return true;
}

void Planner::abort() {
    count_ = 0;
    active_ = false;
    released_ = false;
    t_ = 0;
    scale_ = Scale::None;
    holdSpeed_ = 0;
}

float Planner::speedAt(const Move& m, float t) {
    if (t < m.tAccel)
        return m.vEntry + m.accel * t;
    if (t < m.tAccel + m.tCruise)
        return m.vCruise;
    const float v = m.vCruise - m.accel * (t - m.tAccel - m.tCruise);
    return v > 0 ? v : 0;
}

void Planner::hold() {
    if (scale_ == Scale::Stopping || scale_ == Scale::Held)
        return;
    if (!active_) { // nothing runs: held at once, and a move queued meanwhile waits
        scale_ = Scale::Held;
        holdSpeed_ = 0;
        return;
    }
    if (scale_ == Scale::None)
        holdSpeed_ = speedAt(moves_[head_], t_);
    scale_ = Scale::Stopping; // from Starting: u falls again from where it rose to
}

void Planner::resume() {
    if (scale_ == Scale::None || scale_ == Scale::Starting)
        return;
    scale_ = active_ ? Scale::Starting : Scale::None; // nothing runs: a new move starts from rest anyway
}

// The planner's clock under a hold: u changes at the executing move's acceleration over dt, then
// the clock advances by k·dt. The time is summed from here on (t0_ restarts at it): the whole-tick
// count is resumed once k is back at 1.
#if defined(__GNUC__)
__attribute__((noinline))  // out of the tick's every-segment path (its stack frame too)
#endif
void Planner::scaledTime(float dt) {
    const Move& m = moves_[head_];
    if (scale_ == Scale::Stopping) {
        holdSpeed_ -= m.accel * dt;
        if (holdSpeed_ <= 0) {
            holdSpeed_ = 0;
            scale_ = Scale::Held;
        }
    } else if (scale_ == Scale::Starting) {
        holdSpeed_ += m.accel * dt;
    }
    if (scale_ != Scale::Held) {
        const float v = speedAt(m, t_);
        if (holdSpeed_ < v) {
            t_ += holdSpeed_ / v * dt;
        } else {
            t_ += dt;
            if (scale_ == Scale::Starting)
                scale_ = Scale::None; // caught up with the plan
        }
    }
    t0_ = t_;
    ticksInMove_ = 0;
}

} // namespace fw
} // namespace delta
