// Trapezoidal look-ahead planner for straight Cartesian moves (sampled by the control tick).
#include "firmware/core/planner.h"

#include <math.h>

namespace delta { namespace fw {

namespace {
float minf(float a, float b) { return a < b ? a : b; }
} // namespace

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
    float d[3];
    float length2 = 0;
    for (int i = 0; i < 3; ++i) {
        d[i] = target[i] - end_[i];
        length2 += d[i] * d[i];
    }
    const float length = sqrtf(length2);
    if (length < 1e-4f || speedMmPerS <= 0 || accelMmPerS2 <= 0)
        return true;
    Move& m = moves_[index(count_)];
    for (int i = 0; i < 3; ++i) {
        m.start[i] = end_[i];
        m.unit[i] = d[i] / length;
    }
    m.lengthMm = length;
    tags_[index(count_)] = tag;
    m.accel = accelMmPerS2;
    m.vNominal = speedMmPerS;
    m.vEntryMax = 0;
    if (count_ > 0) {
        const Move& prev = moves_[index(static_cast<uint8_t>(count_ - 1))];
        // Junction deviation: the corner speed at which a circle of deviation δ tangent to both
        // moves is taken at the centripetal acceleration a.
        const float cosTheta = -(prev.unit[0] * m.unit[0] + prev.unit[1] * m.unit[1] + prev.unit[2] * m.unit[2]);
        float vJunction;
        if (cosTheta > 0.9999f) {
            vJunction = 0;  // reversal
        } else if (cosTheta < -0.9999f) {
            vJunction = 1e9f;  // straight on
        } else {
            const float sinHalf = sqrtf(0.5f * (1.0f - cosTheta));
            vJunction = sqrtf(accelMmPerS2 * junctionDeviationMm * sinHalf / (1.0f - sinHalf));
        }
        m.vEntryMax = minf(vJunction, minf(m.vNominal, prev.vNominal));
    }
    m.vEntry = 0;
    m.vExit = 0;
    for (int i = 0; i < 3; ++i)
        end_[i] = target[i];
    count_ = static_cast<uint8_t>(count_ + 1);
    replan();
    return true;
}

void Planner::replan() {
    const uint8_t n = count_;
    const uint8_t first = active_ ? 1 : 0;
    if (n <= first)
        return;
    // Backward pass: every move must be able to stop by the end of the queue.
    float nextEntry = 0;
    for (int k = n - 1; k >= first; --k) {
        Move& m = moves_[index(static_cast<uint8_t>(k))];
        m.vExit = nextEntry;
        m.vEntry = minf(m.vEntryMax, sqrtf(m.vExit * m.vExit + 2.0f * m.accel * m.lengthMm));
        nextEntry = m.vEntry;
    }
    // Forward pass from the locked move's exit (or rest): no move may accelerate beyond a.
    Move& f = moves_[index(first)];
    f.vEntry = active_ ? moves_[index(0)].vExit : 0.0f;
    for (uint8_t k = first; k < n; ++k) {
        Move& m = moves_[index(k)];
        const float reachable = sqrtf(m.vEntry * m.vEntry + 2.0f * m.accel * m.lengthMm);
        if (m.vExit > reachable)
            m.vExit = reachable;
        if (k + 1 < n)
            moves_[index(static_cast<uint8_t>(k + 1))].vEntry = m.vExit;
        profile(m);
    }
}

void Planner::profile(Move& m) {
    const float a = m.accel, v0 = m.vEntry, v1 = m.vExit;
    float vc = m.vNominal;
    float da = (vc * vc - v0 * v0) / (2.0f * a);
    float dd = (vc * vc - v1 * v1) / (2.0f * a);
    if (da + dd > m.lengthMm) {
        // Triangle: the cruise speed where acceleration and deceleration meet.
        vc = sqrtf(0.5f * (2.0f * a * m.lengthMm + v0 * v0 + v1 * v1));
        if (vc < v0)
            vc = v0;
        if (vc < v1)
            vc = v1;
        da = (vc * vc - v0 * v0) / (2.0f * a);
        dd = (vc * vc - v1 * v1) / (2.0f * a);
    }
    float dc = m.lengthMm - da - dd;
    if (dc < 0)
        dc = 0;
    m.vCruise = vc;
    m.dAccel = da;
    m.dCruise = dc;
    m.tAccel = (vc - v0) / a;
    m.tCruise = vc > 0 ? dc / vc : 0;
    m.total = m.tAccel + m.tCruise + (vc - v1) / a;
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
        t0_ = t_;  // the next move's clock starts at the time carried over
        ticksInMove_ = 0;
        if (count_ == 1) {
            for (int i = 0; i < 3; ++i) {
                posStart_[i] = done.start[i];
                posUnit_[i] = done.unit[i];
            }
            posS_ = done.lengthMm;
            head_ = static_cast<uint8_t>((head_ + 1) % kSlots);
            if (scale_ != Scale::None) {  // the plan came to rest first: held there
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
    if (!active_) {  // nothing runs: held at once, and a move queued meanwhile waits
        scale_ = Scale::Held;
        holdSpeed_ = 0;
        return;
    }
    if (scale_ == Scale::None)
        holdSpeed_ = speedAt(moves_[head_], t_);
    scale_ = Scale::Stopping;  // from Starting: u falls again from where it rose to
}

void Planner::resume() {
    if (scale_ == Scale::None || scale_ == Scale::Starting)
        return;
    scale_ = active_ ? Scale::Starting : Scale::None;  // nothing runs: a new move starts from rest anyway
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
                scale_ = Scale::None;  // caught up with the plan
        }
    }
    t0_ = t_;
    ticksInMove_ = 0;
}

} } // namespace delta::fw
