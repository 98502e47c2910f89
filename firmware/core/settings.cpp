// Default settings of the thesis prototype and their integrity check.
#include "firmware/core/settings.h"

#include <string.h>

#include "core/portable/crc16.h"
#include "core/portable/protocol.h"

namespace delta {
namespace fw {

namespace {
constexpr float kDegToRad = 0.017453292519943295f;
// The stall check (docs/protocol.md, M1106 D and W, from the plant's numbers): the roughest
// runners (A, C) break away upwards at duty 105 (of 255); 160 is 1.5 times that. Driven at 160 a
// free runner moves its first count within 19 ms from rest and turns round within 30 ms.
constexpr uint16_t kStallDuty = 160;
constexpr uint16_t kStallMs = 50;

void column(ColumnSettings& c, float x, float y, float h) {
    c.axisX = x;
    c.axisY = y;
    c.heightMm = h;
    c.linkMm = 230.0f;
    c.countsPerMm = 10000.0f / 163.0f;
    c.minDropMm = 0.0f;
    c.maxDropMm = 420.0f;
    // Tuned on the simulated plant (core/plant, resources/plant/thesis-prototype.plant) with M1101
    // step captures at (0, 0, 100): 300-count steps overshoot about 5 % and settle within 2 % in
    // 0.8–1.0 s, no steady-state error beyond 1 count. V ≈ 255 duty / no-load speed (≈ 800 counts/s).
    c.kp = 12.0f;
    c.ki = 60.0f;
    c.kd = 0.3f;
    c.frictionPwm = 30.0f;
    c.feedForward = 0.3f;
}
} // namespace

void defaultSettings(Settings& s) {
    memset(&s, 0, sizeof s);
    s.magic = kSettingsMagic;
    s.version = kSettingsVersion;
    column(s.column[0], 0.0f, 150.0f, 520.0f);
    column(s.column[1], 135.0f, -80.0f, 520.0f);
    column(s.column[2], -130.0f, -86.0f, 510.0f);
    s.maxTiltDeg = 75.0f;
    s.singularityMarginDeg = 10.0f;
    s.minZMm = 0.0f;
    s.maxSpeedMmPerS = 6.0f;
    s.accelMmPerS2 = 50.0f;
    s.junctionDeviationMm = 0.05f;
    s.runnerMaxMmPerS = 6.0f;
    s.homingFastMmPerS = 6.0f;
    s.homingSlowMmPerS = 2.0f;
    s.homingBackoffMm = 5.0f;
    s.jogMaxMmPerS = 4.0f;
    s.derivativeFilterHz = 30.0f;
    s.homingTimeoutMs = portable::protocol::kHomingLimitMs;
    s.toleranceCounts = 3;
    s.settleMs = 100;
    s.ikDivider = DELTA_FW_DEFAULT_IK_DIVIDER;
    s.maxFollowingCounts = 1500;
    s.stallDuty = kStallDuty;
    s.stallMs = kStallMs;
    sealSettings(s);
}

uint32_t homingBoundMs(const Settings& s) {
    // The paths (firmware.cpp, tickHoming), B the back-off: Clear, off a switch, up to 2·B down
    // at the slow speed L; FastUp, the travel and that 2·B up at the fast speed H; BackOff B down
    // at H; SlowUp B up at L; Park B down at H: (travel + 4·B)/H + 3·B/L.
    if (!(s.homingFastMmPerS > 0 && s.homingSlowMmPerS > 0))
        return s.homingTimeoutMs; // (no path ends)
    float travelMm = 0;
    for (uint8_t i = 0; i < 3; ++i)
        if (s.column[i].maxDropMm > travelMm)
            travelMm = s.column[i].maxDropMm;
    const float b = s.homingBackoffMm;
    const float pathS = (travelMm + 4.0f * b) / s.homingFastMmPerS + 3.0f * b / s.homingSlowMmPerS;
    // Margin: a quarter of that (a runner may lag its set point by the homing lead; a rough one
    // ramps up slower), and S + 1 s for each of the two rests (BackOff, Park: every runner within T
    // for S after the PID settles, about 1 s on the plant). Defaults (travel 420 mm, B 5 mm,
    // H 6 mm/s, L 2 mm/s, S 100 ms): 80.8 s of paths, a bound of 103.2 s.
    const float boundMs = 1250.0f * pathS + 2.0f * (static_cast<float>(s.settleMs) + 1000.0f);
    const float ceilingMs = static_cast<float>(s.homingTimeoutMs);
    return boundMs < ceilingMs ? static_cast<uint32_t>(boundMs) : s.homingTimeoutMs;
}

void thesisGains(Settings& s) {
    for (int i = 0; i < 3; ++i) {
        s.column[i].kp = 0.5f;
        s.column[i].ki = 0.001f;
        s.column[i].kd = 0.3f;
        s.column[i].frictionPwm = 0.0f;
        s.column[i].feedForward = 0.0f;
    }
    sealSettings(s);
}

void sealSettings(Settings& s) {
    s.magic = kSettingsMagic;
    s.version = kSettingsVersion;
    s.crc = portable::crc16Ccitt(reinterpret_cast<const uint8_t*>(&s), offsetof(Settings, crc));
}

bool settingsValid(const Settings& s) {
    return s.magic == kSettingsMagic && s.version == kSettingsVersion &&
           s.crc == portable::crc16Ccitt(reinterpret_cast<const uint8_t*>(&s), offsetof(Settings, crc));
}

bool upgradeSettings(Settings& s) {
    constexpr size_t crcAt = offsetof(Settings, stallDuty);
    uint16_t crc;
    memcpy(&crc, reinterpret_cast<const uint8_t*>(&s) + crcAt, sizeof crc);
    if (s.magic != kSettingsMagic || s.version != 1 ||
        crc != portable::crc16Ccitt(reinterpret_cast<const uint8_t*>(&s), crcAt))
        return false;
    s.stallDuty = kStallDuty;
    s.stallMs = kStallMs;
    sealSettings(s);
    return true;
}

void settingsGeometry(const Settings& s, portable::Geometry<float>& g) {
    for (int i = 0; i < 3; ++i) {
        const ColumnSettings& c = s.column[i];
        portable::Column<float>& k = g.column[i];
        k.axisX = c.axisX;
        k.axisY = c.axisY;
        k.heightMm = c.heightMm;
        k.linkMm = c.linkMm;
        k.effectorOffsetX = 0.0f;
        k.effectorOffsetY = 0.0f;
        k.minDropMm = c.minDropMm;
        k.maxDropMm = c.maxDropMm;
        k.minTiltRad = 0.0f;
        k.maxTiltRad = s.maxTiltDeg * kDegToRad;
    }
    g.minZMm = s.minZMm;
    g.singularityMarginRad = s.singularityMarginDeg * kDegToRad;
}

} // namespace fw
} // namespace delta
