// The step-response capture (M1101): see capture.h.
#include "firmware/core/capture.h"

#include "firmware/core/pid.h"

namespace delta {
namespace fw {

bool StepCapture::sample(Hal& hal, int32_t setpointQ, int32_t position, int16_t duty) {
    if (tick_ == 0)
        startUs_ = hal.micros(); // t = 0: the first tick that acts on the step
    if (tick_ % decimation_ == 0 && count_ < target_) {
        Sample& s = samples_[count_++];
        s.tUs = hal.micros() - startUs_;
        s.setpoint = (setpointQ + Pid::kSetpointOne / 2) >> 12;
        s.position = position;
        s.output = duty;
    }
    ++tick_;
    if (count_ < target_)
        return false;
    returning_ = true;
    return true;
}

} // namespace fw
} // namespace delta
