// Implementation of the firmware-in-the-loop rig: simavr core, plant stepping on a cycle timer, pin wiring, tick probe,
// pty.
#include "firmware/boards/simavr/mega_rig.h"

#include <avr_ioport.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_cycle_timers.h>
#include <sim_elf.h>
#include <sim_io.h>
#include <sim_irq.h>

extern "C" {
#include <parts/uart_pty.h> // the parts headers lack the extern "C" guard of the core's
}

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace delta::fil {

namespace {

// ATmega2560 data-space addresses (I/O address + 0x20, avr-libc iomxx0_1.h).
constexpr avr_io_addr_t kPortA = 0x22;
constexpr avr_io_addr_t kGpior0 = 0x3E; // the control tick's cycle probe
constexpr avr_io_addr_t kSpl = 0x5D;    // stack pointer, low byte (SPH follows)
constexpr uint32_t kSramStart = 0x200;
constexpr uint8_t kPaint = 0xA5;
constexpr avr_io_addr_t kTccr1a = 0x80;
constexpr avr_io_addr_t kOcr1a = 0x88;
constexpr avr_io_addr_t kOcr4[3] = {0xA8, 0xAA, 0xAC};
constexpr uint8_t kCom1a1 = 0x80;
constexpr uint32_t kPwmTop = 255; // Timer4 in 8-bit fast PWM mode (pins.h)

// Wiring (firmware/boards/mega2560/pins.h): direction bits on PORTA, encoder and switch pins.
constexpr uint8_t kIn1Bit[3] = {0, 2, 4};
constexpr uint8_t kIn2Bit[3] = {1, 3, 5};
struct Pin {
    char port;
    uint8_t bit;
};
constexpr Pin kEncoderA[3] = {{'E', 4}, {'D', 0}, {'D', 2}};
constexpr Pin kEncoderB[3] = {{'E', 5}, {'D', 1}, {'D', 3}};
constexpr Pin kSwitch[3] = {{'C', 7}, {'C', 6}, {'C', 5}};
constexpr Pin kServoPin = {'B', 5};
constexpr Pin kPwmPin[3] = {{'H', 3}, {'H', 4}, {'H', 5}};

// Gray-code state (A << 1 | B) for a count modulo 4: 00 → 10 → 11 → 01 counts up, as the
// firmware's decoder (firmware/boards/mega2560/main.cpp) expects.
constexpr uint8_t kGray[4] = {0, 2, 3, 1};

// Transitions closer than this would outrun the encoder ISRs (≈ 60 cycles each).
constexpr avr_cycle_count_t kMinEdgeSpacingCycles = 160;

} // namespace

struct MegaRig::Impl {
    uart_pty_t pty{};
    bool ptyOpen = false;
    std::string linkPath;
    avr_cycle_count_t cyclesPerStep = 1600;
    avr_cycle_count_t edgeSpacing[plant::kColumns] = {};
    bool edgeTimerArmed[plant::kColumns] = {};
};

struct RigCallbacks {
    static avr_cycle_count_t plantStep(avr_t*, avr_cycle_count_t when, void* param) {
        auto* rig = static_cast<MegaRig*>(param);
        rig->stepPlant();
        return when + rig->impl_->cyclesPerStep;
    }

    template <int Column> static avr_cycle_count_t edge(avr_t*, avr_cycle_count_t when, void* param) {
        auto* rig = static_cast<MegaRig*>(param);
        rig->emitEncoderEdge(Column);
        if (rig->emitted_[Column] == rig->plant_.encoderCount(Column)) {
            rig->impl_->edgeTimerArmed[Column] = false;
            return 0;
        }
        return when + rig->impl_->edgeSpacing[Column];
    }

    static avr_cycle_count_t profileSample(avr_t* avr, avr_cycle_count_t when, void* param) {
        auto* rig = static_cast<MegaRig*>(param);
        if (rig->profiling_ && rig->inTick_)
            ++rig->profile_[avr->pc];
        rig->noteStack();
        return when + 997;
    }

    static void probeWrite(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* param) {
        auto* rig = static_cast<MegaRig*>(param);
        avr->data[addr] = v;
        rig->noteStack();
        if (v != 0) {
            rig->tickEntryCycle_ = avr->cycle;
            rig->inTick_ = true;
        } else if (rig->inTick_) {
            rig->inTick_ = false;
            const uint64_t cycles = avr->cycle - rig->tickEntryCycle_;
            TickStats& t = rig->ticks_;
            ++t.count;
            t.totalCycles += cycles;
            t.minCycles = std::min<uint64_t>(t.minCycles, cycles);
            t.maxCycles = std::max<uint64_t>(t.maxCycles, cycles);
            if (t.samples.size() < 10'000'000)
                t.samples.push_back(static_cast<uint32_t>(cycles));
        }
    }

    static void pinChange(PinWaveform& w, avr_t* avr, uint32_t value) {
        const bool level = value != 0;
        if (level == w.level)
            return;
        w.level = level;
        ++w.edges;
        if (level) {
            if (w.risingCycle != 0)
                w.lastPeriodCycles = avr->cycle - w.risingCycle;
            w.risingCycle = avr->cycle;
        } else if (w.risingCycle != 0) {
            w.lastHighCycles = avr->cycle - w.risingCycle;
        }
    }
    static void servoPin(avr_irq_t*, uint32_t value, void* param) {
        auto* rig = static_cast<MegaRig*>(param);
        pinChange(rig->servoPin_, rig->avr_, value);
    }
    template <int Column> static void pwmPin(avr_irq_t*, uint32_t value, void* param) {
        auto* rig = static_cast<MegaRig*>(param);
        pinChange(rig->pwmPin_[Column], rig->avr_, value);
    }
};

uint64_t TickStats::percentile(double p) const {
    if (samples.empty())
        return 0;
    std::vector<uint32_t> s = samples;
    const size_t k = std::min(s.size() - 1, static_cast<size_t>(p / 100.0 * static_cast<double>(s.size())));
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(k), s.end());
    return s[k];
}

MegaRig::MegaRig(const plant::Params& params, const std::string& elfPath)
    : plant_(params), impl_(std::make_unique<Impl>()) {
    elf_firmware_t firmware{};
    if (elf_read_firmware(elfPath.c_str(), &firmware) != 0) {
        error_ = "cannot read the firmware " + elfPath;
        return;
    }
    avr_ = avr_make_mcu_by_name("atmega2560");
    if (avr_ == nullptr) {
        error_ = "simavr has no atmega2560";
        return;
    }
    avr_init(avr_);
    avr_->frequency = frequencyHz();
    avr_->log = LOG_ERROR;
    avr_load_firmware(avr_, &firmware);
    avr_->frequency = frequencyHz();

    // Paint the SRAM so that stackLowWater() can find the deepest stack byte written between the
    // sampled stack-pointer values (crt0 overwrites .data/.bss; the stack area keeps the paint).
    for (uint32_t a = kSramStart; a <= avr_->ramend; ++a)
        avr_->data[a] = kPaint;

    impl_->cyclesPerStep = static_cast<avr_cycle_count_t>(std::lround(params.subStepS * frequencyHz()));
    plant_.setDriversEnabled(true); // the L298N has no enable line of its own: EN is the PWM

    // Switches at their power-on levels before the first instruction. The encoder pins stay at
    // the reset level (count 0 = 00) without an IRQ: simavr 1.6 starts a per-cycle poll for a
    // low pin while INTn is still in its reset low-level mode, and never stops it (12x slower).
    for (int c = 0; c < plant::kColumns; ++c) {
        lastSwitchOpen_[c] = plant_.switchOpen(c);
        setInput(kSwitch[c].port, kSwitch[c].bit, lastSwitchOpen_[c]);
    }

    avr_register_io_write(avr_, kGpior0, &RigCallbacks::probeWrite, this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ(kServoPin.port), kServoPin.bit),
                            &RigCallbacks::servoPin, this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('H'), kPwmPin[0].bit), &RigCallbacks::pwmPin<0>,
                            this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('H'), kPwmPin[1].bit), &RigCallbacks::pwmPin<1>,
                            this);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('H'), kPwmPin[2].bit), &RigCallbacks::pwmPin<2>,
                            this);

    avr_cycle_timer_register(avr_, impl_->cyclesPerStep, &RigCallbacks::plantStep, this);
    avr_cycle_timer_register(avr_, 997, &RigCallbacks::profileSample, this);
}

MegaRig::~MegaRig() {
    // No uart_pty_stop(): in simavr 1.6 it joins a reader thread that never leaves select().
    // The process ends right after the rig, which closes the pty.
    if (impl_ && !impl_->linkPath.empty())
        unlink(impl_->linkPath.c_str());
    if (avr_ != nullptr)
        avr_terminate(avr_);
}

std::string MegaRig::openPty(const std::string& linkPath) {
    if (avr_ == nullptr)
        return {};
    // Without this the UART sleeps the emulator on every poll of an empty receiver: it crawls.
    uint32_t flags = 0;
    avr_ioctl(avr_, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(AVR_UART_FLAG_POLL_SLEEP | AVR_UART_FLAG_STDIO);
    avr_ioctl(avr_, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);

    uart_pty_init(avr_, &impl_->pty);
    uart_pty_connect(&impl_->pty, '0');
    impl_->ptyOpen = true;
    const std::string path = impl_->pty.port[0].slavename;
    if (!linkPath.empty()) {
        unlink(linkPath.c_str());
        if (symlink(path.c_str(), linkPath.c_str()) == 0)
            impl_->linkPath = linkPath;
    }
    return path;
}

bool MegaRig::run(uint64_t cycles) {
    const avr_cycle_count_t end = avr_->cycle + cycles;
    while (avr_->cycle < end) {
        const int state = avr_run(avr_);
        if (state == cpu_Done || state == cpu_Crashed)
            return false;
    }
    return true;
}

void MegaRig::enableTickProfile() {
    profiling_ = true;
}

uint32_t MegaRig::ramEnd() const {
    return avr_->ramend;
}

void MegaRig::noteStack() {
    const uint32_t sp = avr_->data[kSpl] | (static_cast<uint32_t>(avr_->data[kSpl + 1]) << 8);
    if (sp < stackLow_)
        stackLow_ = sp;
}

uint32_t MegaRig::stackLowWater() const {
    // From the lowest sampled stack pointer, go down while the bytes are no longer the paint
    // (eight painted bytes in a row end the stack's footprint).
    uint32_t low = stackLow_;
    int painted = 0;
    for (uint32_t a = stackLow_; a > kSramStart && painted < 8; --a) {
        if (avr_->data[a] == kPaint) {
            ++painted;
        } else {
            painted = 0;
            low = a;
        }
    }
    return low;
}

uint64_t MegaRig::cycle() const {
    return avr_ ? avr_->cycle : 0;
}

double MegaRig::simTimeS() const {
    return static_cast<double>(cycle()) / frequencyHz();
}

uint64_t MegaRig::encoderBacklog(int column) const {
    const int64_t d = static_cast<int64_t>(plant_.encoderCount(column)) - emitted_[column];
    return static_cast<uint64_t>(d < 0 ? -d : d);
}

void MegaRig::setInput(char port, uint8_t bit, bool level) {
    const int i = port - 'A';
    const uint8_t mask = static_cast<uint8_t>(1u << bit);
    externalMask_[i] |= mask;
    external_[i] = static_cast<uint8_t>(level ? (external_[i] | mask) : (external_[i] & ~mask));
    avr_ioport_external_t e{};
    e.name = static_cast<unsigned long>(port) & 0x7F;
    e.mask = externalMask_[i];
    e.value = external_[i];
    avr_ioctl(avr_, AVR_IOCTL_IOPORT_SET_EXTERNAL(port), &e);
    avr_raise_irq(avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ(port), bit), level ? 1 : 0);
}

void MegaRig::stepPlant() {
    const uint8_t portA = avr_->data[kPortA];
    for (int c = 0; c < plant::kColumns; ++c) {
        const bool in1 = (portA >> kIn1Bit[c]) & 1, in2 = (portA >> kIn2Bit[c]) & 1;
        const uint32_t ocr = avr_->data[kOcr4[c]] | (static_cast<uint32_t>(avr_->data[kOcr4[c] + 1]) << 8);
        const double magnitude = std::min(1.0, static_cast<double>(ocr) / kPwmTop);
        const double sign = (in1 && !in2) ? 1.0 : (in2 && !in1) ? -1.0 : 0.0;
        plant_.setDuty(c, sign * magnitude);
    }
    const bool servoOn = (avr_->data[kTccr1a] & kCom1a1) != 0;
    const uint32_t ocr1a = avr_->data[kOcr1a] | (static_cast<uint32_t>(avr_->data[kOcr1a + 1]) << 8);
    plant_.setServoPulseUs(servoOn ? ocr1a / 2.0 : 0.0);

    plant_.step();

    for (int c = 0; c < plant::kColumns; ++c) {
        const bool open = plant_.switchOpen(c);
        if (open != lastSwitchOpen_[c]) {
            lastSwitchOpen_[c] = open;
            setInput(kSwitch[c].port, kSwitch[c].bit, open);
        }
        const int64_t behind = static_cast<int64_t>(plant_.encoderCount(c)) - emitted_[c];
        if (behind != 0 && !impl_->edgeTimerArmed[c]) {
            const auto n = static_cast<avr_cycle_count_t>(behind < 0 ? -behind : behind);
            impl_->edgeSpacing[c] = std::max(kMinEdgeSpacingCycles, impl_->cyclesPerStep / n);
            impl_->edgeTimerArmed[c] = true;
            emitEncoderEdge(c);
            if (emitted_[c] == plant_.encoderCount(c)) {
                impl_->edgeTimerArmed[c] = false;
            } else {
                avr_cycle_timer_t timer = c == 0   ? &RigCallbacks::edge<0>
                                          : c == 1 ? &RigCallbacks::edge<1>
                                                   : &RigCallbacks::edge<2>;
                avr_cycle_timer_register(avr_, impl_->edgeSpacing[c], timer, this);
            }
        }
    }
}

void MegaRig::emitEncoderEdge(int column) {
    const int32_t target = plant_.encoderCount(column);
    if (emitted_[column] == target)
        return;
    const uint8_t before = kGray[static_cast<uint32_t>(emitted_[column]) & 3u];
    emitted_[column] += target > emitted_[column] ? 1 : -1;
    const uint8_t after = kGray[static_cast<uint32_t>(emitted_[column]) & 3u];
    const uint8_t changed = before ^ after;
    if (changed & 2)
        setInput(kEncoderA[column].port, kEncoderA[column].bit, (after & 2) != 0);
    if (changed & 1)
        setInput(kEncoderB[column].port, kEncoderB[column].bit, (after & 1) != 0);
}

} // namespace delta::fil
