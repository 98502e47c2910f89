// Bring-up app: a few one-line commands that exercise a board's HAL without the firmware core (wiring checks, emulator
// harness self-test).
//
//   D <a> <b> <c>   motor duties −255..255 (applied by the control tick)
//   E / X           motors enabled / disabled
//   S <us>          servo 0 pulse width [µs], 0 = no pulses
//   Q               report: "Q t=<ms> c=<a>,<b>,<c> sw=<a><b><c> d=<a>,<b>,<c>" (sw: 1 = open)
//   W <byte>        store one settings byte; R: read it back ("R <byte>" or "R none")
// Every command answers "ok" (or "err"). The control tick counts ms and applies the duties.
#include "firmware/boards/common/board_app.h"

#include <stddef.h>
#include <stdint.h>

namespace delta {
namespace fw {
namespace board {

namespace {

constexpr uint8_t kRxSize = 64;
volatile uint8_t rxRing[kRxSize];
volatile uint8_t rxHead = 0;
uint8_t rxTail = 0;
char line[48];
uint8_t lineLength = 0;
volatile int16_t duty[3] = {0, 0, 0};
volatile uint32_t tickCount = 0;

void put(const char* s) {
    size_t n = 0;
    while (s[n] != '\0')
        ++n;
    size_t done = 0;
    while (done < n) {
        done += boardHal().serialWrite(reinterpret_cast<const uint8_t*>(s) + done, n - done);
        boardHal().watchdogKick();
    }
}

void putInt(int32_t v) {
    char buf[12];
    uint8_t i = sizeof buf;
    buf[--i] = '\0';
    const bool negative = v < 0;
    uint32_t u = negative ? static_cast<uint32_t>(-(v + 1)) + 1u : static_cast<uint32_t>(v);
    do {
        buf[--i] = static_cast<char>('0' + u % 10);
        u /= 10;
    } while (u != 0);
    if (negative)
        buf[--i] = '-';
    put(buf + i);
}

const char* parseInt(const char* p, int32_t& out, bool& ok) {
    while (*p == ' ')
        ++p;
    bool negative = false;
    if (*p == '-') {
        negative = true;
        ++p;
    }
    if (*p < '0' || *p > '9') {
        ok = false;
        return p;
    }
    int32_t v = 0;
    while (*p >= '0' && *p <= '9')
        v = v * 10 + (*p++ - '0');
    out = negative ? -v : v;
    return p;
}

void execute() {
    Hal& hal = boardHal();
    bool ok = true;
    const char* p = line + 1;
    int32_t v[3] = {0, 0, 0};
    switch (line[0]) {
    case 'D':
        for (int32_t& x : v)
            p = parseInt(p, x, ok);
        if (ok) {
            hal.enterCritical();
            for (uint8_t c = 0; c < 3; ++c)
                duty[c] = static_cast<int16_t>(v[c]);
            hal.exitCritical();
        }
        break;
    case 'E':
        hal.setMotorsEnabled(true);
        break;
    case 'X':
        hal.setMotorsEnabled(false);
        break;
    case 'S':
        p = parseInt(p, v[0], ok);
        if (ok)
            hal.setServoPulseUs(0, static_cast<uint16_t>(v[0]));
        break;
    case 'Q': {
        hal.enterCritical();
        const uint32_t t = tickCount;
        hal.exitCritical();
        put("Q t=");
        putInt(static_cast<int32_t>(t));
        put(" c=");
        for (uint8_t c = 0; c < 3; ++c) {
            hal.enterCritical();
            const int32_t count = hal.encoderCount(c);
            hal.exitCritical();
            putInt(count);
            put(c < 2 ? "," : " sw=");
        }
        for (uint8_t c = 0; c < 3; ++c)
            put(hal.limitSwitchOpen(c) ? "1" : "0");
        put(" d=");
        for (uint8_t c = 0; c < 3; ++c) {
            putInt(duty[c]);
            put(c < 2 ? "," : "\n");
        }
        break;
    }
    case 'W': {
        p = parseInt(p, v[0], ok);
        const uint8_t b = static_cast<uint8_t>(v[0]);
        if (ok)
            ok = hal.storeSettings(&b, 1);
        break;
    }
    case 'R': {
        uint8_t b = 0;
        if (hal.loadSettings(&b, 1)) {
            put("R ");
            putInt(b);
            put("\n");
        } else {
            put("R none\n");
        }
        break;
    }
    default:
        ok = false;
        break;
    }
    put(ok ? "ok\n" : "err\n");
}

} // namespace

void appBegin() {
    put("bringup ");
    put(boardHal().boardName());
    put("\n");
}

void appRxByte(uint8_t byte) {
    const uint8_t next = static_cast<uint8_t>((rxHead + 1) % kRxSize);
    if (next != rxTail) {
        rxRing[rxHead] = byte;
        rxHead = next;
    }
}

void appControlTick() {
    ++tickCount;
    for (uint8_t c = 0; c < 3; ++c)
        boardHal().setMotorDuty(c, duty[c]);
}

void appPoll() {
    Hal& hal = boardHal();
    hal.watchdogKick();
    while (rxTail != rxHead) {
        const char ch = static_cast<char>(rxRing[rxTail]);
        rxTail = static_cast<uint8_t>((rxTail + 1) % kRxSize);
        if (ch == '\n' || ch == '\r') {
            if (lineLength > 0) {
                line[lineLength] = '\0';
                execute();
            }
            lineLength = 0;
        } else if (lineLength + 1 < static_cast<uint8_t>(sizeof line)) {
            line[lineLength++] = ch;
        }
    }
}

} // namespace board
} // namespace fw
} // namespace delta
