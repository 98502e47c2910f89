// Board glue to the firmware core: forwards the board's interrupts and main loop to delta::fw::Firmware.
#include "firmware/boards/common/board_app.h"
#include "firmware/core/firmware.h"

namespace delta {
namespace fw {
namespace board {

namespace {
Firmware firmware(boardHal());
}

void appBegin() {
    firmware.begin();
}
void appRxByte(uint8_t byte) {
    firmware.onRxByte(byte);
}
void appControlTick() {
    firmware.controlTick();
}
void appPoll() {
    firmware.poll();
}

} // namespace board
} // namespace fw
} // namespace delta
