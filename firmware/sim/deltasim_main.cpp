// deltasim: the firmware core on the simulated thesis robot, serving the wire protocol on a pseudo-terminal or on
// stdin/stdout.
//
// Usage: deltasim [--pty [--link PATH]] [--realtime | --speed N | --fast] [--baud B]
//                 [--exec-log FILE] [--params FILE] [--true-geometry FILE]
//                 [--perturb SEED [--perturb-mm A]] [--dump-params FILE] [--settings FILE]
//                 [--instant] [--fault KIND:COLUMN[@SECONDS]]... [--truth-log FILE [--pen-z MM]]
// See docs/deltasim.md.
#include "firmware/core/firmware.h"
#include "firmware/sim/simulated_robot.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fcntl.h>
#include <fstream>
#include <memory>
#include <optional>
#include <poll.h>
#include <string>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>
#include <vector>

namespace {

volatile std::sig_atomic_t gStop = 0;
void onSignal(int) {
    gStop = 1;
}

// A fault to inject at a simulated time (--fault).
struct FaultPlan {
    enum class Kind { BrokenWire, DeadEncoder, MotorOff, Jam } kind;
    int column;
    double atS;
    bool done = false;
};

struct Options {
    bool pty = false;
    std::string link;
    double speed = 1.0; // simulated seconds per wall second; 0 = as fast as possible
    double baud = 0;
    std::string execLog;
    std::string truthLog;
    // The drawing height for the truth log's pen contact: the thesis drawing job's
    // (resources/jobs/thesis-drawing.sketch.json: the pen on the bed, Z 0).
    double penZ = 0;
    struct ParamFile {
        std::string path;
        bool geometryOnly;
    };
    std::vector<ParamFile> paramFiles; // --params and --true-geometry, applied in order
    std::optional<uint64_t> perturbSeed;
    double perturbMm = 1.0;
    std::string dumpParams;
    std::string settings;
    bool instant = false;
    std::vector<FaultPlan> faults;
    double exitAfterIdleS = 3.0; // stdin mode: after EOF, exit when the firmware is silent this long
};

const char* const kUsage =
    "usage: deltasim [options]\n"
    "  --pty               serve on a new pseudo-terminal; its path is printed on stdout\n"
    "  --link PATH         with --pty: also make PATH a symlink to it (removed on exit)\n"
    "  (default: serve on stdin/stdout)\n"
    "  --realtime          simulated time follows the wall clock (default)\n"
    "  --speed N           simulated time runs N times the wall clock\n"
    "  --fast              as fast as possible\n"
    "  --baud B            pace bytes both ways at their wire time (10 bits a byte)\n"
    "  --exec-log FILE     write every command line the firmware executes\n"
    "  --truth-log FILE    write the plant's true state every 1 ms of simulated time, after a header\n"
    "                      row naming the columns (t_s; the effector x y z in mm; the encoder counts\n"
    "                      A B C; the firmware's commanded x y z; each runner's set point minus its\n"
    "                      count; pen contact 0/1), the arrival of each byte >= 0x80 (the out-of-band\n"
    "                      bytes) and each executing-line report as it leaves: exec <t> <report>\n"
    "  --pen-z MM          the drawing height for the truth log's pen contact: 1 when the effector Z\n"
    "                      is at most MM + 0.05 (default 0: the thesis drawing job's, pen on the bed)\n"
    "  --params FILE       plant parameters (key = value; see resources/plant/)\n"
    "  --true-geometry FILE  the robot's true geometry (geometry keys of a parameter file only)\n"
    "  --perturb SEED      perturb the true geometry (axes, heights, links) by a seeded amount\n"
    "  --perturb-mm A      ... uniformly within +-A mm (default 1)\n"
    "  --dump-params FILE  write the effective plant parameters (after --perturb) to FILE\n"
    "  --settings FILE     the board's settings storage (M500/M501); default: memory\n"
    "  --instant           motion disabled: motion commands complete at once (parsed, logged)\n"
    "  --fault KIND:COL[@S]  inject a fault on column A|B|C at simulated second S (default 0);\n"
    "                      KIND: broken-wire, dead-encoder, motor-off, jam (repeatable)\n"
    "  --help\n";

[[noreturn]] void usageError(const std::string& why) {
    std::fprintf(stderr, "deltasim: %s\n%s", why.c_str(), kUsage);
    std::exit(2);
}

double number(const std::string& flag, const char* text, double min) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text, &end);
    if (*text == '\0' || *end != '\0' || errno == ERANGE || !(v >= min))
        usageError(flag + ": '" + text + "' is not a number >= " + std::to_string(min));
    return v;
}

FaultPlan parseFault(const std::string& text) {
    const auto colon = text.find(':');
    if (colon == std::string::npos || colon + 2 > text.size())
        usageError("--fault " + text + ": expected KIND:COLUMN[@SECONDS]");
    const std::string kind = text.substr(0, colon);
    FaultPlan f{FaultPlan::Kind::BrokenWire, 0, 0.0};
    if (kind == "broken-wire")
        f.kind = FaultPlan::Kind::BrokenWire;
    else if (kind == "dead-encoder")
        f.kind = FaultPlan::Kind::DeadEncoder;
    else if (kind == "motor-off")
        f.kind = FaultPlan::Kind::MotorOff;
    else if (kind == "jam")
        f.kind = FaultPlan::Kind::Jam;
    else
        usageError("--fault " + text + ": unknown kind '" + kind + "' (broken-wire, dead-encoder, motor-off, jam)");
    const char col = text[colon + 1];
    if (col < 'A' || col > 'C')
        usageError("--fault " + text + ": the column is A, B or C");
    f.column = col - 'A';
    const std::string rest = text.substr(colon + 2);
    if (!rest.empty()) {
        if (rest[0] != '@')
            usageError("--fault " + text + ": expected @SECONDS after the column");
        f.atS = number("--fault", rest.c_str() + 1, 0);
    }
    return f;
}

void applyFault(delta::sim::SimulatedRobot& robot, const FaultPlan& f) {
    delta::plant::Faults& faults = robot.faults();
    switch (f.kind) {
    case FaultPlan::Kind::BrokenWire:
        faults.switchWireBroken[f.column] = true;
        break;
    case FaultPlan::Kind::DeadEncoder:
        faults.encoderDead[f.column] = true;
        break;
    case FaultPlan::Kind::MotorOff:
        faults.motorDisconnected[f.column] = true;
        break;
    case FaultPlan::Kind::Jam:
        faults.runnerJammed[f.column] = true;
        break;
    }
}

Options parseOptions(int argc, char** argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&]() -> const char* {
            if (i + 1 >= argc)
                usageError(a + " needs a value");
            return argv[++i];
        };
        if (a == "--pty")
            o.pty = true;
        else if (a == "--link")
            o.link = value();
        else if (a == "--realtime")
            o.speed = 1.0;
        else if (a == "--speed") {
            o.speed = number(a, value(), 0);
            if (o.speed <= 0)
                usageError("--speed must be positive (use --fast for as fast as possible)");
        } else if (a == "--fast")
            o.speed = 0;
        else if (a == "--baud")
            o.baud = number(a, value(), 50);
        else if (a == "--exec-log")
            o.execLog = value();
        else if (a == "--truth-log")
            o.truthLog = value();
        else if (a == "--pen-z")
            o.penZ = number(a, value(), -1000);
        else if (a == "--params")
            o.paramFiles.push_back({value(), false});
        else if (a == "--true-geometry")
            o.paramFiles.push_back({value(), true});
        else if (a == "--perturb")
            o.perturbSeed = static_cast<uint64_t>(number(a, value(), 0));
        else if (a == "--perturb-mm")
            o.perturbMm = number(a, value(), 0);
        else if (a == "--settings")
            o.settings = value();
        else if (a == "--dump-params")
            o.dumpParams = value();
        else if (a == "--fault")
            o.faults.push_back(parseFault(value()));
        else if (a == "--instant")
            o.instant = true;
        else if (a == "--help" || a == "-h") {
            std::fputs(kUsage, stdout);
            std::exit(0);
        } else
            usageError("unknown option " + a);
    }
    if (!o.link.empty() && !o.pty)
        usageError("--link needs --pty");
    return o;
}

// The serial side: a pty master, or stdin/stdout.
class Endpoint {
public:
    virtual ~Endpoint() = default;
    // Reads what is there, at most `max` bytes, without blocking; false at end of input (stdin
    // closed). What is not read stays in the kernel's buffer: a host writing faster than the wire
    // takes its bytes is held back there (its write blocks, or returns EAGAIN), as by a real port.
    virtual bool readAvailable(std::vector<uint8_t>& into, size_t max) = 0;
    // Writes as much of `out` as the other side takes, erasing what was written.
    virtual void writeSome(std::vector<uint8_t>& out) = 0;
    virtual int pollFd() const = 0;
};

void setNonBlocking(int fd) {
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
}

class PtyEndpoint final : public Endpoint {
public:
    PtyEndpoint() {
        master_ = posix_openpt(O_RDWR | O_NOCTTY);
        if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
            std::perror("deltasim: cannot open a pseudo-terminal");
            std::exit(1);
        }
        // Raw from the start, so that nothing the firmware sends is echoed back to it or
        // translated before a host opens the slave and sets its own mode.
        termios t{};
        tcgetattr(master_, &t);
        cfmakeraw(&t);
        tcsetattr(master_, TCSANOW, &t);
        setNonBlocking(master_);
        path_ = ptsname(master_);
    }
    ~PtyEndpoint() override { close(master_); }
    const std::string& path() const { return path_; }

    bool readAvailable(std::vector<uint8_t>& into, size_t max) override {
        uint8_t buf[4096];
        for (;;) {
            if (max == 0)
                return true;
            const ssize_t n = ::read(master_, buf, std::min(sizeof buf, max));
            if (n > 0) {
                hostAway_ = false;
                into.insert(into.end(), buf, buf + n);
                max -= static_cast<size_t>(n);
                continue;
            }
            // EIO: every slave descriptor is closed (the host went away); it may come back.
            if (n < 0 && errno == EIO)
                hostAway_ = true;
            else if (n < 0 && errno == EAGAIN)
                hostAway_ = false;
            return true;
        }
    }
    void writeSome(std::vector<uint8_t>& out) override {
        if (hostAway_) {
            out.clear(); // nobody on the line: the bytes are lost, as on a real wire
            return;
        }
        while (!out.empty()) {
            const ssize_t n = ::write(master_, out.data(), out.size());
            if (n <= 0)
                return;
            out.erase(out.begin(), out.begin() + n);
        }
    }
    int pollFd() const override { return master_; }
    bool hostAway() const { return hostAway_; }

private:
    int master_ = -1;
    std::string path_;
    bool hostAway_ = false;
};

class StdioEndpoint final : public Endpoint {
public:
    StdioEndpoint() : inFlags_(fcntl(STDIN_FILENO, F_GETFL)), outFlags_(fcntl(STDOUT_FILENO, F_GETFL)) {
        setNonBlocking(STDIN_FILENO);
        setNonBlocking(STDOUT_FILENO);
    }
    ~StdioEndpoint() override { // the descriptors may be a terminal shared with the shell
        fcntl(STDIN_FILENO, F_SETFL, inFlags_);
        fcntl(STDOUT_FILENO, F_SETFL, outFlags_);
    }
    bool readAvailable(std::vector<uint8_t>& into, size_t max) override {
        if (eof_)
            return false;
        uint8_t buf[4096];
        for (;;) {
            if (max == 0)
                return true;
            const ssize_t n = ::read(STDIN_FILENO, buf, std::min(sizeof buf, max));
            if (n > 0) {
                into.insert(into.end(), buf, buf + n);
                max -= static_cast<size_t>(n);
                continue;
            }
            if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR))
                eof_ = true;
            return !eof_;
        }
    }
    void writeSome(std::vector<uint8_t>& out) override {
        while (!out.empty()) {
            const ssize_t n = ::write(STDOUT_FILENO, out.data(), out.size());
            if (n < 0 && errno == EPIPE) {
                gStop = 1;
                return;
            }
            if (n <= 0)
                return;
            out.erase(out.begin(), out.begin() + n);
        }
    }
    int pollFd() const override { return STDIN_FILENO; }

private:
    int inFlags_, outFlags_;
    bool eof_ = false;
};

// --instant with --baud: simulated time jumps through the moves, so a wire paced in simulated
// time would run as fast as the clock jumps. The wire is then paced here in wall time instead (the
// robot itself is unpaced): each byte is due 10/B s after the one before it, or after it was handed
// over, whichever is later; a byte reaches the other side only once it is due.
class WallWire {
public:
    using Clock = std::chrono::steady_clock;
    explicit WallWire(double baud)
        : byte_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(10.0 / baud))) {}

    void toFirmware(const std::vector<uint8_t>& bytes, Clock::time_point now) {
        queue(rx_, rxFree_, bytes.data(), bytes.size(), now);
    }
    // Room towards the firmware: as SimulatedRobot, at most kWireBufferBytes on their way.
    size_t roomToFirmware() const {
        return delta::sim::SimulatedRobot::kWireBufferBytes -
               std::min(delta::sim::SimulatedRobot::kWireBufferBytes, rx_.size());
    }
    // Towards the host the firmware is unpaced in this mode (nothing holds it back): beyond
    // kMaxToHost bytes waiting, the oldest are dropped, like an overrun.
    void toHost(const uint8_t* data, size_t n, Clock::time_point now) {
        queue(tx_, txFree_, data, n, now);
        if (tx_.size() > kMaxToHost)
            tx_.erase(tx_.begin(), tx_.end() - static_cast<std::ptrdiff_t>(kMaxToHost));
    }
    static constexpr size_t kMaxToHost = 1 << 16;
    void dueToFirmware(Clock::time_point now, std::vector<uint8_t>& into) { take(rx_, now, into); }
    void dueToHost(Clock::time_point now, std::vector<uint8_t>& into) { take(tx_, now, into); }
    bool idle() const { return rx_.empty() && tx_.empty(); }

private:
    struct Byte {
        uint8_t value;
        Clock::time_point due;
    };
    void queue(std::deque<Byte>& q, Clock::time_point& free, const uint8_t* data, size_t n, Clock::time_point now) {
        for (size_t i = 0; i < n; ++i) {
            free = std::max(free, now) + byte_;
            q.push_back({data[i], free});
        }
    }
    static void take(std::deque<Byte>& q, Clock::time_point now, std::vector<uint8_t>& into) {
        while (!q.empty() && q.front().due <= now) {
            into.push_back(q.front().value);
            q.pop_front();
        }
    }
    Clock::duration byte_;
    std::deque<Byte> rx_, tx_;
    Clock::time_point rxFree_{}, txFree_{};
};

// --truth-log: its columns (the header row), then a line per sample (writeTruth).
constexpr const char* kTruthHeader = "t_s x_mm y_mm z_mm A B C cx_mm cy_mm cz_mm eA eB eC pen\n";
// Pen contact: the effector within this of the drawing height or below it (the firmware's
// motion-done tolerance, M1106 T 3 counts, is 0.049 mm of runner travel; a runner that settled
// there keeps the effector within about that in Z).
constexpr double kPenBandMm = 0.05;

// One line of --truth-log: t, the plant's effector, its encoders, the firmware's commanded point,
// each runner's set point minus its count (the firmware's error, counts), pen contact (the
// effector's Z at or below penZ + kPenBandMm).
void writeTruth(std::FILE* log, const delta::sim::SimulatedRobot& robot, double penZ) {
    const delta::plant::Vec3 e = robot.effectorMm();
    const delta::plant::Plant& pl = robot.plant();
    const delta::fw::Firmware& fw = robot.firmware();
    float err[3];
    for (uint8_t c = 0; c < 3; ++c)
        err[c] = fw.setpoint(c) - static_cast<float>(fw.position(c));
    std::fprintf(log, "%.4f %.5f %.5f %.5f %d %d %d %.5f %.5f %.5f %.3f %.3f %.3f %d\n", robot.timeS(), e.x, e.y, e.z,
                 pl.encoderCount(0), pl.encoderCount(1), pl.encoderCount(2), fw.commanded(0), fw.commanded(1),
                 fw.commanded(2), static_cast<double>(err[0]), static_cast<double>(err[1]), static_cast<double>(err[2]),
                 e.z <= penZ + kPenBandMm ? 1 : 0);
}

// --truth-log: "exec <t> <report>" for each executing-line report in the firmware's output
// (framing stripped), t its simulated time (to the log's 1 ms interval).
void logExecReports(std::FILE* log, const uint8_t* data, size_t n, double t, std::string& line) {
    for (size_t i = 0; i < n; ++i) {
        const char c = static_cast<char>(data[i]);
        if (c != '\n') {
            if (line.size() < 256)
                line += c;
            continue;
        }
        const size_t at = line.find(delta::portable::protocol::kExecReport);
        if (at != std::string::npos) {
            std::string report = line.substr(at);
            const size_t crc = report.find(delta::portable::protocol::kCrcMark);
            if (crc != std::string::npos)
                report.resize(crc);
            while (!report.empty() && (report.back() == '\r' || report.back() == ' '))
                report.pop_back();
            std::fprintf(log, "exec %.4f %s\n", t, report.c_str());
        }
        line.clear();
    }
}

// The simulated robot's configuration from the options: plant parameter files (in order),
// --perturb, --dump-params, the wire's pacing (wallWire for --instant --baud), settings, --instant.
// False (its message printed) when a file cannot be read or written.
bool configure(const Options& opt, delta::sim::SimConfig& config, std::optional<WallWire>& wallWire) {
    for (const Options::ParamFile& file : opt.paramFiles) {
        if (auto err = delta::plant::loadParams(file.path, config.params, file.geometryOnly)) {
            std::fprintf(stderr, "deltasim: %s\n", err->toString().c_str());
            return false;
        }
    }
    if (opt.perturbSeed)
        delta::plant::perturbGeometry(config.params, *opt.perturbSeed, opt.perturbMm);
    if (!opt.dumpParams.empty()) {
        std::ofstream dump(opt.dumpParams, std::ios::trunc);
        dump << "# deltasim effective plant parameters\n" << delta::plant::formatParams(config.params);
        if (!dump) {
            std::fprintf(stderr, "deltasim: cannot write %s\n", opt.dumpParams.c_str());
            return false;
        }
    }
    // --instant --baud: the wire is paced in wall time by WallWire, the robot runs unpaced.
    if (opt.instant && opt.baud > 0)
        wallWire.emplace(opt.baud);
    config.hal.baud = wallWire ? 0 : opt.baud;
    config.hal.settingsPath = opt.settings;
    config.instantMotion = opt.instant;
    return true;
}

// --exec-log and --truth-log opened for writing; false (its message printed) when one cannot be.
bool openLogs(const Options& opt, std::ofstream& execLog, std::FILE*& truthLog) {
    if (!opt.execLog.empty()) {
        execLog.open(opt.execLog, std::ios::trunc);
        if (!execLog) {
            std::fprintf(stderr, "deltasim: cannot write the exec log %s\n", opt.execLog.c_str());
            return false;
        }
    }
    // The plant's truth, for tests that check what the robot did (docs/deltasim.md, --truth-log).
    if (!opt.truthLog.empty()) {
        truthLog = std::fopen(opt.truthLog.c_str(), "w");
        if (!truthLog) {
            std::fprintf(stderr, "deltasim: cannot write the truth log %s\n", opt.truthLog.c_str());
            return false;
        }
        std::fputs(kTruthHeader, truthLog);
    }
    return true;
}

// The serial side: a new pty (its path printed on stdout, --link made a symlink to it) or
// stdin/stdout; null (its message printed) when the link cannot be made.
std::unique_ptr<Endpoint> openEndpoint(const Options& opt) {
    if (!opt.pty)
        return std::make_unique<StdioEndpoint>();
    auto pty = std::make_unique<PtyEndpoint>();
    if (!opt.link.empty()) {
        struct stat st {};
        if (lstat(opt.link.c_str(), &st) == 0) {
            if (!S_ISLNK(st.st_mode)) {
                std::fprintf(stderr, "deltasim: --link %s exists and is not a symlink\n", opt.link.c_str());
                return nullptr;
            }
            unlink(opt.link.c_str());
        }
        if (symlink(pty->path().c_str(), opt.link.c_str()) != 0) {
            std::fprintf(stderr, "deltasim: cannot link %s: %s\n", opt.link.c_str(), std::strerror(errno));
            return nullptr;
        }
    }
    std::printf("%s\n", pty->path().c_str());
    std::fflush(stdout);
    return pty;
}

// The serving loop: bytes from the endpoint to the robot (as many as the wire has room for),
// timed faults, simulated time advanced (paced, flat out or warped), the robot's bytes back.
class Server {
public:
    using Clock = std::chrono::steady_clock;
    Server(Options& opt, const delta::sim::SimConfig& config, Endpoint& endpoint, std::optional<WallWire>& wallWire,
           std::FILE* truthLog)
        : opt_(opt), robot_(config), endpoint_(endpoint), wallWire_(wallWire), truthLog_(truthLog) {}
    delta::sim::SimulatedRobot& robot() { return robot_; }
    void run();

private:
    void takeInput();
    void injectFaults();
    double nextStep(bool warp);
    void advance(double step);
    void passOutput();
    bool finished() const;

    static constexpr uint64_t kTruthIntervalNs = 1000000; // 1 kHz of simulated time
    static constexpr double kFastChunkS = 0.002;          // --fast (and --instant while busy): simulated time per turn
    // --fast while the robot is idle (nothing received, planner empty, settled): the clock runs this
    // many times the wall clock instead of flat out. Flat out, an idle deltasim burnt a core and its
    // clock ran away (15 082 simulated seconds in one test), so its once-a-second M154 reports came
    // ~1000 times a wall second and flooded the link. Now (measured) ~17 simulated seconds a wall
    // second (each turn's 1 ms poll and the 20 ms chunk limit cap it below 50), 17 reports a second,
    // ~6 % of a core; dwells and timed faults still pass that much faster than real time.
    static constexpr double kFastIdleSpeed = 50.0;
    static constexpr double kMaxChunkS = 0.020; // real time: never more than this per turn
    static constexpr size_t kMaxPendingOut = 1 << 16;

    Options& opt_;
    delta::sim::SimulatedRobot robot_;
    Endpoint& endpoint_;
    std::optional<WallWire>& wallWire_;
    std::FILE* truthLog_;
    uint64_t nextTruthNs_ = kTruthIntervalNs; // the next sample's time: a whole number of intervals
    Clock::time_point wallStart_ = Clock::now();
    double simStart_ = robot_.timeS();
    bool paced_ = false;                  // the last turn followed the wall clock
    std::vector<uint8_t> in_, out_, due_; // due: --instant --baud, bytes the wall-paced wire delivered
    std::string truthLine_;               // --truth-log: the firmware's output line being assembled
    std::optional<double> eofAt_;         // stdin closed at this simulated time
    double lastOutputAt_ = 0;
    bool warnedLag_ = false;
};

void Server::run() {
    while (!gStop) {
        takeInput();
        injectFaults();
        const bool warp = opt_.instant && robot_.busy();
        const double step = nextStep(warp);
        if (step > 0)
            advance(step);
        if (warp) { // the clock jumped: real time continues from here
            wallStart_ = Clock::now();
            simStart_ = robot_.timeS();
        }
        passOutput();
        if (finished())
            break;
        if (paced_) {
            pollfd p{endpoint_.pollFd(), POLLIN, 0};
            if (!out_.empty())
                p.events |= POLLOUT;
            poll(&p, 1, 1);
            if (p.revents & POLLHUP)
                usleep(1000); // pty with no host: POLLHUP stays set; do not spin
        }
    }
    endpoint_.writeSome(out_);
}

void Server::takeInput() {
    // Only as many bytes as the wire has room for (SimulatedRobot::kWireBufferBytes): the rest
    // waits in the pty, so a flood holds the host back instead of filling deltasim's memory.
    const size_t room = wallWire_ ? wallWire_->roomToFirmware() : robot_.writeRoom();
    if (!endpoint_.readAvailable(in_, room > in_.size() ? room - in_.size() : 0) && !eofAt_)
        eofAt_ = robot_.timeS();
    if (wallWire_) {
        const auto now = Clock::now();
        wallWire_->toFirmware(in_, now);
        in_.clear();
        wallWire_->dueToFirmware(now, due_);
    }
    std::vector<uint8_t>& toRobot = wallWire_ ? due_ : in_;
    if (toRobot.empty())
        return;
    const size_t taken = robot_.write(toRobot.data(), toRobot.size());
    if (truthLog_) {
        for (size_t i = 0; i < taken; ++i)
            if (toRobot[i] >= 0x80) {
                std::fprintf(truthLog_, "byte 0x%02x %.4f\n", toRobot[i], robot_.timeS());
                writeTruth(truthLog_, robot_, opt_.penZ); // the state the byte finds
            }
    }
    toRobot.erase(toRobot.begin(), toRobot.begin() + static_cast<std::ptrdiff_t>(taken));
}

void Server::injectFaults() {
    for (FaultPlan& f : opt_.faults) {
        if (!f.done && robot_.timeS() >= f.atS) {
            applyFault(robot_, f);
            f.done = true;
        }
    }
}

// The simulated time of this turn: flat out a chunk, paced what the wall clock says it is behind.
double Server::nextStep(bool warp) {
    const bool fastIdle = opt_.speed == 0 && !robot_.busy() && out_.empty();
    const double speed = fastIdle ? kFastIdleSpeed : opt_.speed;
    const bool pacedNow = speed > 0 && !warp;
    if (pacedNow && !paced_) { // from flat out (or a warp) to the wall clock: start from here
        wallStart_ = Clock::now();
        simStart_ = robot_.timeS();
    }
    paced_ = pacedNow;
    if (!paced_)
        return kFastChunkS;
    const double wall = std::chrono::duration<double>(Clock::now() - wallStart_).count();
    double behind = simStart_ + wall * speed - robot_.timeS();
    if (behind > kMaxChunkS) {
        // Starved of CPU: let simulated time lag instead of catching up in a burst, so
        // that paced bytes never leave faster than their wire time.
        if (behind > 0.5 && !warnedLag_ && !fastIdle) {
            std::fprintf(stderr, "deltasim: the simulation cannot keep up with --speed %g\n", opt_.speed);
            warnedLag_ = true;
        }
        wallStart_ = Clock::now();
        simStart_ = robot_.timeS() + kMaxChunkS;
        behind = kMaxChunkS;
    }
    return std::max(behind, 0.0);
}

void Server::advance(double step) {
    if (!truthLog_) {
        robot_.advance(step);
        return;
    }
    // In pieces that end on the log's interval, each interval's end logged (a sample at every
    // whole millisecond of simulated time).
    double left = step;
    while (left > 0) {
        const double due =
            nextTruthNs_ > robot_.timeNs() ? static_cast<double>(nextTruthNs_ - robot_.timeNs()) * 1e-9 : 0;
        const double piece = std::min(left, std::max(due, 1e-4));
        robot_.advance(piece);
        left -= piece;
        // The firmware's executing-line reports, with the simulated time they left at.
        if (const size_t n = robot_.available(); n > 0 && !wallWire_) {
            const size_t before = out_.size();
            out_.resize(before + n);
            robot_.read(out_.data() + before, n);
            logExecReports(truthLog_, out_.data() + before, n, robot_.timeS(), truthLine_);
            lastOutputAt_ = robot_.timeS();
        }
        if (robot_.timeNs() >= nextTruthNs_) {
            writeTruth(truthLog_, robot_, opt_.penZ);
            nextTruthNs_ = (robot_.timeNs() / kTruthIntervalNs + 1) * kTruthIntervalNs;
        }
    }
    std::fflush(truthLog_);
}

void Server::passOutput() {
    const size_t pending = robot_.available();
    if (pending > 0) {
        if (wallWire_) {
            std::vector<uint8_t> produced(pending);
            robot_.read(produced.data(), pending);
            wallWire_->toHost(produced.data(), pending, Clock::now());
        } else {
            const size_t before = out_.size();
            out_.resize(before + pending);
            robot_.read(out_.data() + before, pending);
        }
        lastOutputAt_ = robot_.timeS();
    }
    if (wallWire_)
        wallWire_->dueToHost(Clock::now(), out_);
    endpoint_.writeSome(out_);
    if (out_.size() > kMaxPendingOut) // nobody reads: keep the newest, like an overrun
        out_.erase(out_.begin(), out_.end() - static_cast<std::ptrdiff_t>(kMaxPendingOut));
}

// Stdin mode: its end read, everything delivered, and the firmware silent for exitAfterIdleS.
bool Server::finished() const {
    return eofAt_ && in_.empty() && due_.empty() && robot_.pendingToFirmware() == 0 &&
           (!wallWire_ || wallWire_->idle()) && robot_.timeS() - std::max(*eofAt_, lastOutputAt_) > opt_.exitAfterIdleS;
}

} // namespace

int main(int argc, char** argv) {
    Options opt = parseOptions(argc, argv);
    delta::sim::SimConfig config;
    std::optional<WallWire> wallWire;
    if (!configure(opt, config, wallWire))
        return 1;
    std::ofstream execLog;
    std::FILE* truthLog = nullptr;
    if (!openLogs(opt, execLog, truthLog))
        return 1;

    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::signal(SIGPIPE, SIG_IGN);

    std::unique_ptr<Endpoint> endpoint = openEndpoint(opt);
    if (!endpoint)
        return 1;
    Server server(opt, config, *endpoint, wallWire, truthLog);
    if (execLog.is_open())
        server.robot().setExecutedLineHandler([&execLog](const std::string& line) {
            execLog << line << '\n' << std::flush;
        });
    server.run();
    if (truthLog)
        std::fclose(truthLog);

    if (!opt.link.empty())
        unlink(opt.link.c_str());
    return 0;
}
