// The C version of Pid::update (the reference of the assembly one) in its own namespace, for pid_equivalence.cpp.
#define DELTA_PID_C_UPDATE
#define delta delta_ref
#include "firmware/core/pid.cpp"
#undef delta

namespace {
delta_ref::fw::Pid refPid;
}

extern "C" {
void refConfigure(float kp, float ki, float kd, float dtS, float filterHz, float outMax, float friction, float ff) {
    refPid.configure(kp, ki, kd, dtS, filterHz, outMax, friction, ff);
}
void refReset(int32_t input, float output) {
    refPid.reset(input, output);
}
void refShift(int32_t delta) {
    refPid.shiftInput(delta);
}
int16_t refUpdate(int32_t sp, int32_t input, int32_t vel) {
    return refPid.update(sp, input, vel);
}
const void* refState() {
    return &refPid;
}
unsigned refSize() {
    return sizeof refPid;
}
}
