// The main loop's critical section for its edits of state the control tick reads: interrupts off
// from construction to the end of the scope (Hal::enterCritical / exitCritical).
#pragma once

#include "firmware/hal/hal.h"

namespace delta {
namespace fw {

class Critical {
public:
    explicit Critical(Hal& hal) : hal_(hal) { hal_.enterCritical(); }
    ~Critical() { hal_.exitCritical(); }
    Critical(const Critical&) = delete;
    Critical& operator=(const Critical&) = delete;

private:
    Hal& hal_;
};

} // namespace fw
} // namespace delta
