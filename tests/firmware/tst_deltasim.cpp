// deltasim over a real pseudo-terminal: banner, M115, home + move + M114, --baud pacing, exec log, host reopening the
// port, --link, clean exit.
#include "core/portable/delta_kinematics.h"
#include "core/portable/protocol.h"

#include <QtTest>

#include <QFile>
#include <QFileInfo>
#include <QProcess>
#include <QTemporaryDir>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <fcntl.h>
#include <poll.h>
#include <string>
#include <termios.h>
#include <unistd.h>

namespace {

using Clock = std::chrono::steady_clock;

const QString kDeltasim = QStringLiteral(DELTA_BINARY_DIR "/bin/deltasim");

// A host on the slave side of deltasim's pty, in raw mode, as a sender would open it.
class Port {
public:
    bool open(const QString& path) {
        fd_ = ::open(path.toLocal8Bit().constData(), O_RDWR | O_NOCTTY | O_NONBLOCK);
        if (fd_ < 0)
            return false;
        termios t{};
        tcgetattr(fd_, &t);
        cfmakeraw(&t);
        tcsetattr(fd_, TCSANOW, &t); // not TCSAFLUSH: keep what is already waiting (the banner)
        return true;
    }
    void close() {
        if (fd_ >= 0)
            ::close(fd_);
        fd_ = -1;
    }
    ~Port() { close(); }
    int fd() const { return fd_; }
    void send(const std::string& line) {
        const std::string bytes = line + "\n";
        size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
            if (n > 0)
                done += static_cast<size_t>(n);
            else
                usleep(1000);
        }
    }
    // Reads until `text` has been received followed by a newline; returns everything read
    // (also on timeout). Each byte's arrival time goes to `times` if given.
    std::string readUntil(const std::string& text, int timeoutMs, std::vector<Clock::time_point>* times = nullptr) {
        const auto end = Clock::now() + std::chrono::milliseconds(timeoutMs);
        while (Clock::now() < end) {
            const auto at = buffer_.find(text);
            if (at != std::string::npos) {
                const auto nl = buffer_.find('\n', at);
                if (nl != std::string::npos) {
                    std::string out = buffer_.substr(0, nl + 1);
                    buffer_.erase(0, nl + 1);
                    return out;
                }
            }
            pollfd p{fd_, POLLIN, 0};
            poll(&p, 1, 5);
            char chunk[512];
            const ssize_t n = ::read(fd_, chunk, sizeof chunk);
            if (n > 0) {
                buffer_.append(chunk, static_cast<size_t>(n));
                if (times)
                    times->insert(times->end(), static_cast<size_t>(n), Clock::now());
            }
        }
        std::string out = buffer_;
        buffer_.clear();
        return out;
    }

private:
    int fd_ = -1;
    std::string buffer_;
};

// Starts deltasim with args and returns the slave path it printed.
QString start(QProcess& process, const QStringList& args) {
    process.setProgram(kDeltasim);
    process.setArguments(args);
    process.setProcessChannelMode(QProcess::SeparateChannels);
    process.start();
    if (!process.waitForStarted(5000))
        return {};
    for (int i = 0; i < 100 && !process.canReadLine(); ++i)
        process.waitForReadyRead(100);
    return QString::fromLocal8Bit(process.readLine()).trimmed();
}

double field(const std::string& text, const std::string& key) {
    const auto at = text.find(key);
    return at == std::string::npos ? NAN : std::stod(text.substr(at + key.size()));
}

// A process's peak resident memory [kB] (VmHWM), -1 when unknown.
long peakRssKb(qint64 pid) {
    QFile status(QStringLiteral("/proc/%1/status").arg(pid));
    if (!status.open(QIODevice::ReadOnly))
        return -1;
    for (const QByteArray& line : status.readAll().split('\n'))
        if (line.startsWith("VmHWM:"))
            return line.mid(6).trimmed().split(' ').value(0).toLong();
    return -1;
}

void stop(QProcess& process) {
    process.terminate();
    process.waitForFinished(5000);
}

} // namespace

class TstDeltasim : public QObject {
    Q_OBJECT

private slots:
    void bannerAndM115OnThePty();
    void homeMoveAndReportPosition();
    void baudPacesTheReplies();
    void instantBaudPacesInWallTime();
    void hostMayCloseAndReopen();
    void linkAndCleanExit();
    void badParameterFileIsRefused();
    void servesStdinAndExitsAfterIt();
    void faultFlagBreaksASwitchWire();
    void perturbedGeometryIsDumped();
    void floodIsHeldBackNotStored();
};

void TstDeltasim::bannerAndM115OnThePty() {
    QProcess sim;
    const QString path = start(sim, {"--pty", "--fast"});
    QVERIFY2(path.startsWith("/dev/pts/"), qPrintable(path));
    Port port;
    QVERIFY(port.open(path));
    const std::string banner = port.readUntil("protocol:1", 5000);
    QVERIFY2(banner.find("echo:DeltaStudio firmware") != std::string::npos, banner.c_str());
    port.send("M115");
    const std::string caps = port.readUntil("ok", 5000);
    QVERIFY2(caps.find("FIRMWARE_NAME:DeltaStudio") != std::string::npos, caps.c_str());
    QVERIFY2(caps.find("Cap:EMERGENCY_PARSER:1") != std::string::npos, caps.c_str());
    stop(sim);
}

void TstDeltasim::homeMoveAndReportPosition() {
    QTemporaryDir dir;
    const QString log = dir.filePath("exec.log");
    QProcess sim;
    const QString path = start(sim, {"--pty", "--fast", "--exec-log", log});
    Port port;
    QVERIFY(port.open(path));
    port.send("G28");
    const std::string homed = port.readUntil("ok", 120000);
    QVERIFY2(homed.find("ok") != std::string::npos && homed.find("Error") == std::string::npos, homed.c_str());
    port.send("G1 X0 Y0 Z100 F1200");
    port.readUntil("ok", 5000);
    port.send("M400");
    const std::string waited = port.readUntil("ok", 120000);
    QVERIFY2(waited.find("ok") != std::string::npos, waited.c_str());
    port.send("M114");
    const std::string pos = port.readUntil("ok", 5000);
    QVERIFY2(std::fabs(field(pos, "X:")) < 0.01 && std::fabs(field(pos, "Y:")) < 0.01 &&
                 std::fabs(field(pos, "Z:") - 100.0) < 0.01,
             pos.c_str());
    // Runner counts against the thesis set points (eq. 5.8–5.10 × eq. 6.1) for (0, 0, 100).
    const double axis[3][2] = {{0, 150}, {135, -80}, {-130, -86}};
    const double height[3] = {520, 520, 510};
    const char* keys[3] = {"Count A:", " B:", " C:"};
    for (int i = 0; i < 3; ++i) {
        const double drop =
            height[i] - std::sqrt(230.0 * 230.0 - axis[i][0] * axis[i][0] - axis[i][1] * axis[i][1]) - 100.0;
        const double setpoint = drop * 10000.0 / 163.0;
        const double counts = field(pos.substr(pos.find("Count")), keys[i]);
        qInfo("column %c: set point %.0f, reached %.0f counts (%.3f %%, eq. 7.1)", 'A' + i, setpoint, counts,
              100.0 * (setpoint - counts) / setpoint);
        QVERIFY2(std::fabs(counts - setpoint) <= 10, pos.c_str());
    }
    stop(sim);
    QFile f(log);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QStringList lines = QString::fromUtf8(f.readAll()).split('\n', Qt::SkipEmptyParts);
    QCOMPARE(lines, QStringList({"G28", "G1 X0 Y0 Z100 F1200", "M400", "M114"}));
}

void TstDeltasim::baudPacesTheReplies() {
    // Real time at 4800 baud: M115's ~265-byte reply takes ~0.55 s of wire; unpaced it would
    // arrive within a few ms.
    QProcess sim;
    const QString path = start(sim, {"--pty", "--realtime", "--baud", "4800"});
    Port port;
    QVERIFY(port.open(path));
    port.readUntil("protocol:1", 5000);
    port.readUntil("\x01", 300); // drain the rest of the banner
    std::vector<Clock::time_point> times;
    port.send("M115");
    const std::string caps = port.readUntil("\nok", 5000, &times);
    const size_t first = caps.find("FIRMWARE_NAME");
    QVERIFY2(first == 0 && times.size() >= caps.size(), caps.c_str());
    const size_t bytes = caps.size() - first;
    QVERIFY(bytes > 150);
    const double measured = std::chrono::duration<double>(times.back() - times[first]).count();
    const double wire = (bytes - 1) * 10.0 / 4800.0;
    qInfo("%zu bytes in %.1f ms at 4800 baud; wire time %.1f ms", bytes, measured * 1e3, wire * 1e3);
    // Never faster than the wire (0.9: an 8-bit byte time would be 0.8). Slower only when the
    // machine starves deltasim of CPU (simulated time then lags), so the upper bound is loose: it
    // catches replies that are not paced by this baud at all (exactness is checked in simulated
    // time by tst_deltasim_robot; a wall-time bound would fail on a loaded machine).
    QVERIFY2(measured > 0.9 * wire - 0.02 && measured < 4.0 * wire + 1.0,
             qPrintable(QString("%1 s measured, %2 s wire").arg(measured).arg(wire)));
    stop(sim);
}

void TstDeltasim::instantBaudPacesInWallTime() {
    // --instant jumps simulated time through the moves; the wire must still take its wall time:
    // 40 move lines written at once (840 bytes, 0.875 s at 9600 baud) cannot all be answered sooner.
    QProcess sim;
    const QString path = start(sim, {"--pty", "--instant", "--baud", "9600"});
    Port port;
    QVERIFY(port.open(path));
    port.readUntil("protocol:1", 5000);
    port.send("G28");
    const std::string homed = port.readUntil("ok", 20000);
    QVERIFY2(homed.find("ok N0") != std::string::npos, homed.c_str());
    std::string block;
    const int lines = 40;
    for (int i = 0; i < lines; ++i)
        block += i % 2 ? "G1 X-5 Y0 Z100 F6000\n" : "G1 X+5 Y0 Z100 F6000\n";
    QCOMPARE(block.size(), size_t(840));
    const auto t0 = Clock::now();
    port.send(block.substr(0, block.size() - 1));
    std::string replies;
    int oks = 0;
    while (oks < lines) {
        const std::string got = port.readUntil("ok", 20000);
        QVERIFY2(got.find("ok") != std::string::npos, (replies + got).c_str());
        QVERIFY2(got.find("Error") == std::string::npos, got.c_str());
        replies += got;
        ++oks;
    }
    const double measured = std::chrono::duration<double>(Clock::now() - t0).count();
    const double wire = double(block.size()) * 10.0 / 9600.0;
    qInfo("%d instant moves: %.0f ms, wire time of the lines %.0f ms", lines, measured * 1e3, wire * 1e3);
    QVERIFY2(measured > 0.95 * wire, qPrintable(QString("%1 s measured, %2 s wire").arg(measured).arg(wire)));
    stop(sim);
}

void TstDeltasim::hostMayCloseAndReopen() {
    QProcess sim;
    const QString path = start(sim, {"--pty", "--fast"});
    {
        Port port;
        QVERIFY(port.open(path));
        port.send("M115");
        QVERIFY(port.readUntil("ok", 5000).find("FIRMWARE_NAME") != std::string::npos);
    }
    usleep(200000); // deltasim sees the host gone and keeps serving
    Port again;
    QVERIFY(again.open(path));
    again.send("M119");
    const std::string sw = again.readUntil("ok", 5000);
    QVERIFY2(sw.find("Reporting endstop status") != std::string::npos, sw.c_str());
    QCOMPARE(sim.state(), QProcess::Running);
    stop(sim);
}

void TstDeltasim::linkAndCleanExit() {
    QTemporaryDir dir;
    const QString link = dir.filePath("delta0");
    QProcess sim;
    const QString path = start(sim, {"--pty", "--fast", "--link", link});
    QVERIFY(QFileInfo(link).isSymLink());
    QCOMPARE(QFileInfo(link).symLinkTarget(), path);
    Port port;
    QVERIFY(port.open(link));
    port.send("M115");
    QVERIFY(port.readUntil("ok", 5000).find("FIRMWARE_NAME") != std::string::npos);
    sim.terminate(); // SIGTERM
    QVERIFY(sim.waitForFinished(5000));
    QCOMPARE(sim.exitStatus(), QProcess::NormalExit);
    QCOMPARE(sim.exitCode(), 0);
    QVERIFY(!QFileInfo::exists(link) && !QFileInfo(link).isSymLink());
}

void TstDeltasim::badParameterFileIsRefused() {
    QTemporaryDir dir;
    const QString file = dir.filePath("bad.plant");
    QFile f(file);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("A.runnerCoulombN = 10\nB.gearStaticNm = -1\n");
    f.close();
    QProcess sim;
    sim.start(kDeltasim, {"--params", file});
    QVERIFY(sim.waitForFinished(5000));
    QCOMPARE(sim.exitCode(), 1);
    const QString err = QString::fromLocal8Bit(sim.readAllStandardError()).trimmed();
    QCOMPARE(err,
             QString("deltasim: %1:2: B.gearStaticNm: break-away friction must be at least the kinetic gearCoulombNm")
                 .arg(file));
}

void TstDeltasim::servesStdinAndExitsAfterIt() {
    QProcess sim;
    sim.start(kDeltasim, {"--fast"});
    QVERIFY(sim.waitForStarted(5000));
    sim.write("M115\nM114\n");
    sim.closeWriteChannel();
    QVERIFY(sim.waitForFinished(30000)); // 3 s of simulated silence after the end of input
    QCOMPARE(sim.exitCode(), 0);
    const QString out = QString::fromLocal8Bit(sim.readAllStandardOutput());
    QVERIFY2(out.startsWith("start\n"), qPrintable(out));
    QVERIFY2(out.contains("FIRMWARE_NAME:DeltaStudio") && out.contains("Count A:0 B:0 C:0"), qPrintable(out));
}

void TstDeltasim::faultFlagBreaksASwitchWire() {
    QProcess sim;
    const QString path = start(sim, {"--pty", "--fast", "--fault", "broken-wire:C@0.5"});
    Port port;
    QVERIFY(port.open(path));
    usleep(300000); // well past 0.5 s of simulated time at --fast
    port.send("M119");
    const std::string sw = port.readUntil("ok", 5000);
    QVERIFY2(sw.find("A: open") != std::string::npos && sw.find("C: TRIGGERED") != std::string::npos, sw.c_str());
    stop(sim);
}

void TstDeltasim::perturbedGeometryIsDumped() {
    QTemporaryDir dir;
    const QString dump = dir.filePath("true.plant");
    QProcess sim;
    const QString path = start(sim, {"--pty", "--fast", "--perturb", "42", "--perturb-mm", "2", "--dump-params", dump});
    QVERIFY(path.startsWith("/dev/pts/"));
    stop(sim);
    QFile f(dump);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QString text = QString::fromUtf8(f.readAll());
    QVERIFY(text.contains("A.runnerCoulombN = 70\n"));
    QVERIFY(!text.contains("A.linkMm = 230\n")); // perturbed
    QVERIFY(!text.contains("C.heightMm = 510\n"));
    // The dump is a valid parameter file: feeding it back reproduces it.
    QProcess again;
    const QString dump2 = dir.filePath("again.plant");
    const QString path2 = start(again, {"--pty", "--fast", "--params", dump, "--dump-params", dump2});
    QVERIFY(path2.startsWith("/dev/pts/"));
    stop(again);
    QFile f2(dump2);
    QVERIFY(f2.open(QIODevice::ReadOnly));
    QCOMPARE(QString::fromUtf8(f2.readAll()), text);
}

void TstDeltasim::floodIsHeldBackNotStored() {
    // A host writing noise as fast as the pty takes it, at --baud 115200: deltasim takes only what
    // the wire has room for (a 4 KiB adapter buffer, then 11 520 bytes a second), the rest stays
    // in the pty and holds the host back; its memory stays flat. Afterwards it answers at once.
    QProcess sim;
    const QString path = start(sim, {"--pty", "--baud", "115200"});
    QVERIFY2(path.startsWith("/dev/pts/"), qPrintable(path));
    Port port;
    QVERIFY(port.open(path));
    QVERIFY(port.readUntil("protocol:1", 10000).find("protocol:1") != std::string::npos);
    const long before = peakRssKb(sim.processId());
    QVERIFY(before > 0);
    std::string noise(65536, '\0');
    uint32_t x = 14;
    for (char& c : noise) { // xorshift32
        x ^= x << 13, x ^= x >> 17, x ^= x << 5;
        c = static_cast<char>(x & 0xFF);
    }
    size_t written = 0;
    const auto end = Clock::now() + std::chrono::seconds(2);
    while (Clock::now() < end) {
        const ssize_t n =
            ::write(port.fd(), noise.data() + written % noise.size(), noise.size() - written % noise.size());
        if (n > 0)
            written += static_cast<size_t>(n);
        else
            usleep(1000);
        char sink[4096];
        while (::read(port.fd(), sink, sizeof sink) > 0) {
        }
    }
    const long peak = peakRssKb(sim.processId());
    qInfo("flood: %zu bytes taken by the pty in 2 s; deltasim peak RSS %ld kB (%ld kB before)", written, peak, before);
    // 2 s of wire time plus the adapter's 4 KiB plus what the kernel's pty buffer holds.
    QVERIFY2(written < 2 * 11520 + 4096 + 256 * 1024, qPrintable(QString::number(written)));
    QVERIFY2(peak - before < 4096, qPrintable(QString::number(peak)));
    // The host drops what it still had queued, ends any feed hold the noise's 0x81 bytes left (the
    // firmware takes real-time bytes anywhere, noise too), ends the noisy line, asks: answered.
    tcflush(port.fd(), TCOFLUSH);
    const char resume = char(delta::portable::protocol::kResumeByte);
    QCOMPARE(::write(port.fd(), &resume, 1), ssize_t(1));
    port.send("");
    port.send("M115");
    const std::string caps = port.readUntil("Cap:RX_BUFFER:", 20000);
    QVERIFY2(caps.find("FIRMWARE_NAME:DeltaStudio") != std::string::npos,
             caps.substr(caps.size() > 400 ? caps.size() - 400 : 0).c_str());
    stop(sim);
}

QTEST_GUILESS_MAIN(TstDeltasim)
#include "tst_deltasim.moc"
