// bench_streaming: job streaming throughput against `deltasim --pty --baud B --instant` — the windowed client vs a
// send-one-wait-for-ok sender, in lines/s and % of the wire's byte rate.
//
// Usage: bench_streaming [--lines N] [--deltasim PATH]. Prints one row per baud rate and sender.
// The same LineProtocol does both: the plain sender is the client with a window of one line.
#include "core/program/program_validation.h"
#include "device/line_protocol.h"
#include "device/serial_transport.h"

#include <QCoreApplication>
#include <QElapsedTimer>
#include <QProcess>
#include <QTemporaryDir>
#include <QThread>

#include <cmath>
#include <cstdio>

using namespace delta::device;

namespace {

struct Row {
    double linesPerS = 0;
    double wirePercent = 0;
    double bytesPerLine = 0;
    bool ok = false;
};

bool waitFor(const std::function<bool()>& done, int timeoutMs) {
    QElapsedTimer t;
    t.start();
    while (!done()) {
        if (t.elapsed() > timeoutMs)
            return false;
        QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
    }
    return true;
}

Row measure(const QString& deltasim, int baud, int lines, bool windowed, bool moves) {
    Row row;
    QTemporaryDir dir;
    QProcess sim;
    sim.setProcessChannelMode(QProcess::ForwardedErrorChannel);
    const QString link = dir.filePath(QStringLiteral("deltasim-bench"));
    sim.start(deltasim, {QStringLiteral("--pty"), QStringLiteral("--link"), link, QStringLiteral("--baud"),
                         QString::number(baud), QStringLiteral("--instant")});
    if (!sim.waitForStarted(5000) || !sim.waitForReadyRead(5000)) {
        std::fprintf(stderr, "bench_streaming: deltasim did not start\n");
        return row;
    }
    SerialTransport port(link, baud);
    if (const Result r = port.open(); !r) {
        std::fprintf(stderr, "bench_streaming: %s\n", qPrintable(r.message()));
        return row;
    }
    LineProtocol::Options o;
    if (!windowed)
        o.maxWindow = 1;
    LineProtocol proto(&port, o);
    bool ready = false;
    QObject::connect(&proto, &LineProtocol::ready, [&] { ready = true; });
    proto.begin();
    if (!waitFor([&] { return ready; }, 10000)) {
        std::fprintf(stderr, "bench_streaming: no handshake at %d baud\n", baud);
        return row;
    }
    proto.send(QStringLiteral("G28"));
    if (!waitFor([&] { return proto.isIdle(); }, 60000))
        return row;
    int accepted = 0;
    QObject::connect(&proto, &LineProtocol::replied, [&](const CommandReply& r) { accepted += r.accepted; });
    const std::uint64_t bytes0 = proto.stats().bytesWritten;
    QElapsedTimer t;
    t.start();
    // Once round a circle in short steps, every line with all three axes: the wire, not the
    // motion, sets the pace (each move takes well under a millisecond of simulated time).
    const double z = delta::homePositionMm(delta::RobotProfile::thesisPrototype()).z() - 80;
    for (int i = 0; i < lines; ++i) {
        const double a = 2 * M_PI * i / lines;
        if (moves)
            proto.send(QStringLiteral("G1 X%1 Y%2 Z%3 F6000")
                           .arg(40 * std::cos(a), 0, 'f', 3)
                           .arg(40 * std::sin(a), 0, 'f', 3)
                           .arg(z, 0, 'f', 3));
        else // the same length on the wire, no planner: the gripper servo with a padded angle
            proto.send(QStringLiteral("M280 P0 S%1").arg(90 + 40 * std::sin(a), 0, 'f', 18));
    }
    if (!waitFor([&] { return proto.isIdle(); }, 600000))
        return row;
    const double s = t.nsecsElapsed() * 1e-9;
    const double bytes = double(proto.stats().bytesWritten - bytes0);
    row.linesPerS = lines / s;
    row.bytesPerLine = bytes / lines;
    row.wirePercent = 100.0 * (bytes / s) / (baud / 10.0);
    row.ok = accepted == lines;
    port.close();
    sim.terminate();
    sim.waitForFinished(3000);
    return row;
}

} // namespace

int main(int argc, char** argv) {
    QCoreApplication app(argc, argv);
    QString deltasim = QStringLiteral(DELTASIM_PATH);
    int lines = 2000;
    const QStringList args = app.arguments();
    for (int i = 1; i + 1 < args.size(); ++i) {
        if (args[i] == QLatin1String("--lines"))
            lines = args[++i].toInt();
        else if (args[i] == QLatin1String("--deltasim"))
            deltasim = args[++i];
    }
    std::printf("bench_streaming: %d G1 lines (CRC framing) against deltasim --pty --baud B --instant\n", lines);
    std::printf("(%% of wire: bytes written per second over baud/10, 8N1)\n");
    std::printf("%8s  %-6s %-22s %10s %12s %10s\n", "baud", "lines", "sender", "lines/s", "bytes/line", "% of wire");
    for (bool moves : {false, true}) {
        for (int baud : {115200, 250000}) {
            for (bool windowed : {true, false}) {
                const Row r = measure(deltasim, baud, lines, windowed, moves);
                std::printf("%8d  %-6s %-22s %10.0f %12.1f %9.1f%%%s\n", baud, moves ? "G1" : "M280",
                            windowed ? "windowed (ADVANCED_OK)" : "send one, wait for ok", r.linesPerS, r.bytesPerLine,
                            r.wirePercent, r.ok ? "" : "  (FAILED)");
                std::fflush(stdout);
            }
        }
    }
    return 0;
}
