// Fixed-point IK of one column (fixed_ik.h): Newton steps on the root from the last samples, no float.
#include "firmware/core/fixed_ik.h"

namespace delta {
namespace fw {
namespace fik {

// The column's set point [1/4096 count] for the point p [Q16 mm] from the history s (updated);
// false (s and targetQ unchanged): use the float IK.
bool columnDrop(const Column& k, State& s, const int32_t p[3], int32_t& targetQ) {
    const int32_t dx = p[0] - k.cx, dy = p[1] - k.cy;
    const uint32_t ax = static_cast<uint32_t>(dx < 0 ? -dx : dx), ay = static_cast<uint32_t>(dy < 0 ? -dy : dy);
    if (ax >= static_cast<uint32_t>(kMaxRoot) || ay >= static_cast<uint32_t>(kMaxRoot))
        return false;
    const uint32_t sx = sqQ16(ax), sy = sqQ16(ay);
    if (sx >= k.link2)
        return false;
    uint32_t r = k.link2 - sx;
    if (sy >= r)
        return false;
    r -= sy;                // R = L² − dx² − dy² [Q16 mm²]
    int32_t w = s.w + s.dw; // the root predicted from the last two samples
    uint16_t inv = s.inv;
    uint8_t age = s.age;
    for (uint8_t i = 0;; ++i) {
        if (w < kMinRoot || w >= kMaxRoot)
            return false;
        const uint32_t ww = sqQ16(static_cast<uint32_t>(w));
        int32_t diff; // R − w²
        if (r >= ww) {
            if (r - ww >= static_cast<uint32_t>(kMaxDiff))
                return false;
            diff = static_cast<int32_t>(r - ww);
        } else {
            if (ww - r >= static_cast<uint32_t>(kMaxDiff))
                return false;
            diff = -static_cast<int32_t>(ww - r);
        }
        const int32_t step = mulQ16(diff * 4, inv) >> 8; // (R − w²) / (2w) [Q16 mm]
        w += step;
        if (step <= kSettle && step >= -kSettle)
            break;
        if (i == 2 || !refine(inv, w))
            return false;
        age = 16; // (refined below as well)
    }
    if (++age >= 16) {
        if (!refine(inv, w))
            return false;
        age = 0;
    }
    const int32_t drop = k.height - p[2] - w;
    if (drop >= kMaxDrop || drop <= -kMaxDrop)
        return false;
    const int32_t change = w - s.w;
    s.dw = static_cast<int16_t>(change < 32768 && change > -32768 ? change : 0);
    s.w = w;
    s.inv = inv;
    s.age = age;
    const int32_t drop16 = drop * 16;
    targetQ = mulQ16(drop16, k.k12) + (mulQ16(drop16, k.k2) >> 16);
    return true;
}

} // namespace fik
} // namespace fw
} // namespace delta
