// delta-fil-mega: runs the Mega 2560 firmware .elf in simavr against the plant model and serves its UART on a pty.
//
//   delta-fil-mega [--elf FILE] [--plant FILE] [--link PATH] [--max-sim-s S] [--max-wall-s S]
//                  [--realtime] [--stats FILE] [--profile FILE] [--waveforms]
// Prints "pty: /dev/pts/N" (and "link: PATH") on stdout once the UART is up, then runs until a
// limit is reached, SIGTERM/SIGINT, or the firmware stops. SIGUSR1 starts a new tick-statistics
// window (and profile), SIGUSR2 writes --stats (and --profile) at once (tests measure the tick over one phase this
// way). --stats writes the control tick's cycle statistics and the pin waveforms as key=value lines on exit
// (docs/performance.md);
// --profile writes "<pc hex> <samples>" of the control tick (map with avr-nm / avr-addr2line).
#include "firmware/boards/simavr/mega_rig.h"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

namespace {

volatile std::sig_atomic_t g_stop = 0;
volatile std::sig_atomic_t g_resetStats = 0;
volatile std::sig_atomic_t g_writeStats = 0;
void onSignal(int) {
    g_stop = 1;
}
void onUsr1(int) {
    g_resetStats = 1;
}
void onUsr2(int) {
    g_writeStats = 1;
}

int usage(const char* why) {
    std::fprintf(stderr,
                 "delta-fil-mega: %s\n"
                 "usage: delta-fil-mega [--elf FILE] [--plant FILE] [--link PATH] [--max-sim-s S]\n"
                 "                      [--max-wall-s S] [--realtime] [--stats FILE] [--profile FILE]\n"
                 "                      [--waveforms]\n",
                 why);
    return 2;
}

void writeStats(const delta::fil::MegaRig& rig, const std::string& path, double wallS) {
    const auto& t = rig.tickStats();
    std::ofstream out(path);
    out << "sim_time_s=" << rig.simTimeS() << "\n"
        << "wall_time_s=" << wallS << "\n"
        << "speed_vs_real_time=" << (wallS > 0 ? rig.simTimeS() / wallS : 0.0) << "\n"
        << "tick_count=" << t.count << "\n"
        << "tick_cycles_min=" << (t.count ? t.minCycles : 0) << "\n"
        << "tick_cycles_mean=" << t.meanCycles() << "\n"
        << "tick_cycles_p99=" << t.percentile(99.0) << "\n"
        << "tick_cycles_max=" << t.maxCycles << "\n"
        << "tick_budget_cycles=" << rig.frequencyHz() / 1000 << "\n"
        << "stack_low_address=" << rig.stackLowWater() << "\n"
        << "stack_max_bytes=" << rig.ramEnd() - rig.stackLowWater() + 1 << "\n"
        << "servo_high_cycles=" << rig.servoPin().lastHighCycles << "\n"
        << "servo_period_cycles=" << rig.servoPin().lastPeriodCycles << "\n"
        << "servo_edges=" << rig.servoPin().edges << "\n";
    for (int c = 0; c < delta::plant::kColumns; ++c) {
        const char n = static_cast<char>('A' + c);
        out << "pwm" << n << "_high_cycles=" << rig.pwmPin(c).lastHighCycles << "\n"
            << "pwm" << n << "_period_cycles=" << rig.pwmPin(c).lastPeriodCycles << "\n"
            << "pwm" << n << "_edges=" << rig.pwmPin(c).edges << "\n"
            << "encoder" << n << "_backlog=" << rig.encoderBacklog(c) << "\n";
    }
}

void writeProfile(const delta::fil::MegaRig& rig, const std::string& path) {
    std::ofstream out(path);
    for (const auto& [pc, n] : rig.tickProfile())
        out << std::hex << pc << std::dec << " " << n << "\n";
}

struct Options {
    std::string elf = DELTA_MEGA_ELF, plantFile, link, statsFile, profileFile;
    double maxSimS = 0, maxWallS = 0;
    bool realtime = false, waveforms = false;
};

// The command line into `o`: -1 to go on, else the exit code (help 0, a bad option usage's).
int parseOptions(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&](const char* name) -> const char* {
            if (i + 1 >= argc) {
                usage((std::string(name) + " needs a value").c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (a == "--elf")
            o.elf = value("--elf");
        else if (a == "--plant")
            o.plantFile = value("--plant");
        else if (a == "--link")
            o.link = value("--link");
        else if (a == "--max-sim-s")
            o.maxSimS = std::atof(value("--max-sim-s"));
        else if (a == "--max-wall-s")
            o.maxWallS = std::atof(value("--max-wall-s"));
        else if (a == "--stats")
            o.statsFile = value("--stats");
        else if (a == "--profile")
            o.profileFile = value("--profile");
        else if (a == "--realtime")
            o.realtime = true;
        else if (a == "--waveforms")
            o.waveforms = true;
        else if (a == "--help" || a == "-h")
            return usage("help"), 0;
        else
            return usage(("unknown option " + a).c_str());
    }
    return -1;
}

// Runs the rig 1 ms of emulated time at a turn until a signal, a limit or the firmware's stop;
// writes the statistics and profile at the end. The exit code (1: the firmware stopped).
int serve(delta::fil::MegaRig& rig, const Options& o) {
    const auto start = std::chrono::steady_clock::now();
    auto wallS = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    const uint64_t slice = rig.frequencyHz() / 1000; // 1 ms of emulated time
    double nextWaveformS = 1.0;
    int rc = 0;
    while (!g_stop) {
        if (!rig.run(slice)) {
            std::fprintf(stderr, "delta-fil-mega: the firmware stopped at %.3f s\n", rig.simTimeS());
            rc = 1;
            break;
        }
        if (g_resetStats) {
            g_resetStats = 0;
            rig.resetTickStats();
        }
        if (g_writeStats) {
            g_writeStats = 0;
            if (!o.statsFile.empty())
                writeStats(rig, o.statsFile, wallS());
            if (!o.profileFile.empty())
                writeProfile(rig, o.profileFile);
        }
        const double simS = rig.simTimeS();
        if (o.maxSimS > 0 && simS >= o.maxSimS)
            break;
        if ((rig.cycle() / slice) % 64 == 0) {
            const double w = wallS();
            if (o.maxWallS > 0 && w >= o.maxWallS)
                break;
            if (o.realtime && simS > w)
                std::this_thread::sleep_for(std::chrono::duration<double>(simS - w));
        }
        if (o.waveforms && simS >= nextWaveformS) {
            nextWaveformS += 1.0;
            std::fprintf(stderr, "t=%.1f servo high %llu period %llu cycles; pwm A high %llu period %llu\n", simS,
                         static_cast<unsigned long long>(rig.servoPin().lastHighCycles),
                         static_cast<unsigned long long>(rig.servoPin().lastPeriodCycles),
                         static_cast<unsigned long long>(rig.pwmPin(0).lastHighCycles),
                         static_cast<unsigned long long>(rig.pwmPin(0).lastPeriodCycles));
        }
    }
    if (!o.statsFile.empty())
        writeStats(rig, o.statsFile, wallS());
    if (!o.profileFile.empty())
        writeProfile(rig, o.profileFile);
    return rc;
}

} // namespace

// simavr 1.6 never frees what elf_read_firmware allocates; not this program's leak to report.
extern "C" const char* __asan_default_options() {
    return "detect_leaks=0";
}

int main(int argc, char** argv) {
    Options o;
    if (const int rc = parseOptions(argc, argv, o); rc >= 0)
        return rc;

    delta::plant::Params params = delta::plant::Params::thesisPrototype();
    if (!o.plantFile.empty()) {
        if (auto err = delta::plant::loadParams(o.plantFile, params)) {
            std::fprintf(stderr, "delta-fil-mega: %s\n", err->toString().c_str());
            return 2;
        }
    }

    delta::fil::MegaRig rig(params, o.elf);
    if (!rig.ok()) {
        std::fprintf(stderr, "delta-fil-mega: %s\n", rig.error().c_str());
        return 1;
    }
    if (!o.profileFile.empty())
        rig.enableTickProfile();
    std::signal(SIGTERM, onSignal);
    std::signal(SIGINT, onSignal);
    std::signal(SIGPIPE, SIG_IGN);
    std::signal(SIGUSR1, onUsr1); // start a new measurement window (tick statistics)
    std::signal(SIGUSR2, onUsr2); // write --stats now

    const std::string pty = rig.openPty(o.link);
    std::printf("pty: %s\n", pty.c_str());
    if (!o.link.empty())
        std::printf("link: %s\n", o.link.c_str());
    std::fflush(stdout);
    return serve(rig, o); // ~MegaRig removes the link; the pty thread ends with the process
}
