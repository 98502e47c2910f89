// Persistent firmware settings (geometry, gains, limits) with the thesis prototype's defaults.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "core/portable/delta_kinematics.h"

namespace delta {
namespace fw {

struct ColumnSettings {
    float axisX, axisY;         // column axis on the bed [mm]
    float heightMm;             // H: bed to the top platform (drop 0, where the switch is)
    float linkMm;               // L
    float countsPerMm;          // encoder counts per mm of runner travel (thesis eq. 6.1: 10000/163)
    float minDropMm, maxDropMm; // runner travel below the top platform
    // PID in counts → PWM duty: kp [duty/count], ki [duty/(count·s)], kd [duty/(count/s)].
    float kp, ki, kd;
    float frictionPwm; // static-friction compensation added in the direction of motion (0 = off)
    float feedForward; // velocity feed-forward [duty/(count/s)]
};

struct Settings {
    uint16_t magic;
    uint16_t version;
    ColumnSettings column[3];
    float maxTiltDeg;           // ball joint: largest link angle from vertical
    float singularityMarginDeg; // links at least this far from horizontal
    float minZMm;               // lowest effector Z
    float maxSpeedMmPerS;       // Cartesian speed limit (and G0 speed)
    float accelMmPerS2;         // Cartesian acceleration
    float junctionDeviationMm;  // look-ahead corner tolerance (Grbl's junction deviation)
    float runnerMaxMmPerS;      // no runner is planned faster than this
    float homingFastMmPerS, homingSlowMmPerS, homingBackoffMm;
    float jogMaxMmPerS;       // M1104 speed cap
    float derivativeFilterHz; // low-pass cut-off of the PID's derivative on measurement
    uint32_t homingTimeoutMs;
    int32_t toleranceCounts; // motion done: every runner within this of its set point ...
    uint16_t settleMs;       // ... for this long
    uint8_t ikDivider;       // IK every this many ticks, set points interpolated between (1: every tick)
    uint8_t reserved;
    int32_t maxFollowingCounts; // following error alarm threshold
    // Version 2: the stall check (safety.h). Version 1 ended here with its CRC (kSettingsV1Bytes).
    uint16_t stallDuty; // |duty| at or above which a runner must move (0: check off) ...
    uint16_t stallMs;   // ... within this time, else the STALL alarm
    uint16_t crc;       // CRC-16 of the bytes before it
};

// The stored size of version 1 (the same fields up to maxFollowingCounts, then its CRC, padded as
// the compiler pads Settings): a board that stored version 1 is read with this size and upgraded.
constexpr size_t kSettingsV1Bytes =
    (offsetof(Settings, stallDuty) + sizeof(uint16_t) + alignof(Settings) - 1) / alignof(Settings) * alignof(Settings);

#ifndef DELTA_FW_DEFAULT_IK_DIVIDER
#define DELTA_FW_DEFAULT_IK_DIVIDER 1
#endif

constexpr uint16_t kSettingsMagic = 0xDE17;
constexpr uint16_t kSettingsVersion = 2;

// The thesis prototype (thesis §6.1, §7.1): columns A (0,150) H520, B (135,−80) H520, C (−130,−86) H510,
// link 230 mm, 10000 counts per 163 mm, runner travel 0..420 mm, tilt ≤ 75°, singularity margin 10°,
// and the project's gains tuned on the simulated plant (Kp 12, Ki 60, Kd 0.3, F 30, V 0.3).
void defaultSettings(Settings& s);

// The thesis' own gains (thesis §6.3): Kp 0.5, Ki 0.001, Kd 0.3, no feed-forward or friction compensation.
void thesisGains(Settings& s);

// The longest a G28 may take before the HOMING alarm "homing timed out" (tickHoming; the column
// named is the first not at its switch): the paths of its phases at their speeds, from a runner at
// the bottom of its travel (maxDropMm, the largest of the three), plus a margin, at most
// homingTimeoutMs (kHomingLimitMs, what a host waits for a homing at most). docs/protocol.md, G28.
uint32_t homingBoundMs(const Settings& s);

// Seals the CRC; checks magic, version and CRC.
void sealSettings(Settings& s);
bool settingsValid(const Settings& s);
// A version-1 record read into the first kSettingsV1Bytes of `s`: when valid (magic, version 1,
// its CRC), the new fields get their defaults, `s` is sealed as the current version, true.
bool upgradeSettings(Settings& s);

// Kinematic model of the settings (angles converted to radians).
void settingsGeometry(const Settings& s, portable::Geometry<float>& g);

} // namespace fw
} // namespace delta
