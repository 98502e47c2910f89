// libFuzzer target: the firmware's receive path (framing, emergency parser, word parser, command handlers) on any
// bytes.
//
// Checks: no crash, no undefined behaviour, no read past a line (ASan/UBSan); a line the fuzzer
// gives, wrapped in correct Marlin framing (N1 … *<xor>), is accepted by a fresh framer; and
// the whole firmware fed the bytes between control ticks and main-loop passes stays sane.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <string>

#include "core/portable/crc16.h"
#include "firmware/core/firmware.h"
#include "firmware/core/line_framer.h"
#include "firmware/core/text.h"

namespace {

// A board with ideal runners: speed proportional to the duty, the switch open above drop 0.
class FuzzHal final : public delta::fw::Hal {
public:
    double runner[3] = {400, 400, 400};
    int16_t duty[3] = {0, 0, 0};
    bool enabled = false;
    uint32_t us = 0;
    std::string stored;

    uint32_t micros() override { return us; }
    void setMotorDuty(uint8_t c, int16_t d) override { duty[c] = d; }
    void setMotorsEnabled(bool on) override { enabled = on; }
    int32_t encoderCount(uint8_t c) override { return static_cast<int32_t>(runner[c]); }
    bool limitSwitchOpen(uint8_t c) override { return runner[c] <= 0; }
    void setServoPulseUs(uint8_t, uint16_t) override {}
    size_t serialWrite(const uint8_t*, size_t n) override { return n; }
    size_t serialTxFree() override { return 64; }
    bool loadSettings(uint8_t* data, size_t n) override {
        if (stored.size() != n)
            return false;
        memcpy(data, stored.data(), n);
        return true;
    }
    bool storeSettings(const uint8_t* data, size_t n) override {
        stored.assign(reinterpret_cast<const char*>(data), n);
        return true;
    }
    void watchdogKick() override {}
    void enterCritical() override {}
    void exitCritical() override {}
    const char* boardName() override { return "fuzz"; }

    void step() {
        for (int c = 0; c < 3; ++c) {
            if (enabled)
                runner[c] += duty[c] * 0.004;
            if (runner[c] < -100)
                runner[c] = -100;
        }
        us += 1000;
    }
};

void checkFraming(const uint8_t* data, size_t size) {
    // The first line of the input, as a command, must be accepted when framed correctly.
    std::string cmd;
    for (size_t i = 0; i < size && i < 60; ++i) {
        const char c = static_cast<char>(data[i]);
        if (c == '\n' || c == '\r')
            break;
        cmd.push_back(c);
    }
    if (cmd.find_first_of("*^;") != std::string::npos || cmd.find('\0') != std::string::npos)
        return;
    std::string line = "N1 " + cmd;
    line += "*" + std::to_string(delta::portable::xorChecksum(line.data(), line.size()));
    char buf[delta::portable::protocol::kMaxLineBytes + 1];
    memcpy(buf, line.data(), line.size());
    delta::fw::LineFramer framer;
    const delta::fw::Frame f = framer.process(buf, line.size(), delta::fw::LineFault::None);
    bool blank = true;
    for (char c : cmd)
        blank = blank && (c == ' ' || c == '\t');
    if (f.status != delta::fw::FrameStatus::Accepted && !blank)
        __builtin_trap();
    if (f.status == delta::fw::FrameStatus::Accepted) {
        delta::fw::Words w;
        delta::fw::parseWords(f.command, w);
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    checkFraming(data, size);

    // The raw bytes as one (possibly over-long) line through the framer and word parser.
    {
        char buf[delta::portable::protocol::kMaxLineBytes + 1];
        const size_t n =
            size < delta::portable::protocol::kMaxLineBytes ? size : delta::portable::protocol::kMaxLineBytes;
        memcpy(buf, data, n);
        delta::fw::LineFramer framer;
        const delta::fw::Frame f =
            framer.process(buf, n, size > n ? delta::fw::LineFault::TooLong : delta::fw::LineFault::None);
        if (f.status == delta::fw::FrameStatus::Accepted) {
            delta::fw::Words w;
            delta::fw::parseWords(f.command, w);
        }
    }

    // The whole firmware: bytes arrive between ticks (unhomed: motion is refused, jogs, settings,
    // reports, framing modes and the emergency parser run).
    FuzzHal hal;
    delta::fw::Firmware fw(hal);
    fw.begin();
    for (size_t i = 0; i < size; ++i) {
        fw.onRxByte(data[i]);
        if ((i & 15) == 15) {
            hal.step();
            fw.controlTick();
            fw.poll();
        }
    }
    for (int i = 0; i < 200; ++i) {
        hal.step();
        fw.controlTick();
        fw.poll();
    }
    return 0;
}
