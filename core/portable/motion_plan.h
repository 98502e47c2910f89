// The motion planner's rules, shared by the firmware's Planner and the host's job time estimate: speed caps, junction
// speed, trapezoid, re-plan.
//
// Header-only C++14 in float, no heap, no exceptions (delta_kinematics.h's rules), so the host
// plans a job with the very arithmetic the firmware runs. A move type M has the fields of
// PlanMove (the firmware's Planner::Move has them and more); the functions are templates on it.
//
// Junction speeds follow Grbl's junction deviation model (S. Jeon's cornering algorithm as used in
// Grbl's planner.c: v² = a·δ·sin(θ/2)/(1 − sin(θ/2))).
#pragma once

#include <math.h>
#include <stdint.h>

#include "core/portable/delta_kinematics.h"

namespace delta {
namespace portable {
namespace plan {

// The firmware's motion limits (M1105 V A J R) as the planner uses them.
struct Limits {
    float maxSpeedMmPerS;      // V: Cartesian speed limit, and the G0 speed
    float accelMmPerS2;        // A
    float junctionDeviationMm; // J
    float runnerMaxMmPerS;     // R: no runner is planned faster than this
};

// One straight move in the queue: geometry, speed limits, the planned entry/exit and its profile.
struct PlanMove {
    float start[3], unit[3];
    float lengthMm, accel;
    float vNominal, vEntryMax, vEntry, vExit;
    float vCruise, dAccel, dCruise, tAccel, tCruise, total; // profile
};

inline float minf(float a, float b) {
    return a < b ? a : b;
}

// The speed a move from `from` to `to` (machine frame) is planned at: the feed (G0: V) capped at
// V, then so that no runner goes faster than R. Runner speed = Jacobian row · effector velocity;
// the row at both ends bounds the move.
inline float moveSpeed(const Geometry<float>& g, const Limits& l, const float from[3], const float to[3], bool rapid,
                       float feedMmPerS) {
    float speed = rapid ? l.maxSpeedMmPerS : feedMmPerS;
    if (speed > l.maxSpeedMmPerS)
        speed = l.maxSpeedMmPerS;
    float d[3], len2 = 0;
    for (int i = 0; i < 3; ++i) {
        d[i] = to[i] - from[i];
        len2 += d[i] * d[i];
    }
    if (len2 > 0) {
        const float len = sqrtf(len2);
        float worst = 0;
        for (int end = 0; end < 2; ++end) {
            const float* p = end ? to : from;
            for (int c = 0; c < 3; ++c) {
                float row[3];
                if (!jacobianRow(g.column[c], p[0], p[1], row))
                    continue;
                const float rate = fabsf(row[0] * d[0] + row[1] * d[1] + row[2] * d[2]) / len;
                if (rate > worst)
                    worst = rate;
            }
        }
        if (worst * speed > l.runnerMaxMmPerS)
            speed = l.runnerMaxMmPerS / worst;
    }
    return speed;
}

// Junction deviation: the corner speed at which a circle of deviation δ tangent to both moves is
// taken at the centripetal acceleration a.
inline float junctionSpeed(const float prevUnit[3], const float unit[3], float accel, float deviationMm) {
    const float cosTheta = -(prevUnit[0] * unit[0] + prevUnit[1] * unit[1] + prevUnit[2] * unit[2]);
    if (cosTheta > 0.9999f)
        return 0; // reversal
    if (cosTheta < -0.9999f)
        return 1e9f; // straight on
    const float sinHalf = sqrtf(0.5f * (1.0f - cosTheta));
    return sqrtf(accel * deviationMm * sinHalf / (1.0f - sinHalf));
}

// Sets m up as the move from `from` to `target` behind `prev` (null: the queue is empty); false
// for a move that adds nothing (zero length, no speed or acceleration).
template <typename M>
inline bool setUp(M& m, const M* prev, const float from[3], const float target[3], float speedMmPerS,
                  float accelMmPerS2, float junctionDeviationMm) {
    float d[3];
    float length2 = 0;
    for (int i = 0; i < 3; ++i) {
        d[i] = target[i] - from[i];
        length2 += d[i] * d[i];
    }
    const float length = sqrtf(length2);
    if (length < 1e-4f || speedMmPerS <= 0 || accelMmPerS2 <= 0)
        return false;
    for (int i = 0; i < 3; ++i) {
        m.start[i] = from[i];
        m.unit[i] = d[i] / length;
    }
    m.lengthMm = length;
    m.accel = accelMmPerS2;
    m.vNominal = speedMmPerS;
    m.vEntryMax = 0;
    if (prev)
        m.vEntryMax = minf(junctionSpeed(prev->unit, m.unit, accelMmPerS2, junctionDeviationMm),
                           minf(m.vNominal, prev->vNominal));
    m.vEntry = 0;
    m.vExit = 0;
    return true;
}

// The trapezoid (or triangle) from vEntry through vCruise ≤ vNominal to vExit.
template <typename M> inline void profile(M& m) {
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

// Re-plans the n queued moves at(0) .. at(n−1); with `locked`, at(0) is being executed and only
// the moves behind it change (they start at its exit speed). Backward pass: every move must be
// able to stop by the end of the queue; forward pass: no move may accelerate beyond a.
template <typename M, typename At> inline void replan(At at, uint8_t n, bool locked) {
    const uint8_t first = locked ? 1 : 0;
    if (n <= first)
        return;
    float nextEntry = 0;
    for (int k = n - 1; k >= first; --k) {
        M& m = at(static_cast<uint8_t>(k));
        m.vExit = nextEntry;
        m.vEntry = minf(m.vEntryMax, sqrtf(m.vExit * m.vExit + 2.0f * m.accel * m.lengthMm));
        nextEntry = m.vEntry;
    }
    M& f = at(first);
    f.vEntry = locked ? at(0).vExit : 0.0f;
    for (uint8_t k = first; k < n; ++k) {
        M& m = at(k);
        const float reachable = sqrtf(m.vEntry * m.vEntry + 2.0f * m.accel * m.lengthMm);
        if (m.vExit > reachable)
            m.vExit = reachable;
        if (k + 1 < n)
            at(static_cast<uint8_t>(k + 1)).vEntry = m.vExit;
        profile(m);
    }
}

} // namespace plan
} // namespace portable
} // namespace delta
