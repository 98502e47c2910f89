// End-to-end on a real pty (deltasim at 20x real time): the feed hold mid-drawing (the plant's true effector stops
// within v²/2a, stays, resumes, the executed-line log equals the job), the same through `deltactl run` with
// SIGTSTP/SIGCONT, the abort in CRC framing and deltactl's Ctrl-C.
#include "deltactl_process.h"
#include "sim_session.h"

#include "core/portable/delta_kinematics.h"
#include "core/portable/protocol.h"
#include "core/profile/robot_profile.h"
#include "device/frame.h"
#include "device/job_streamer.h"
#include "device/robot_session.h"

#include <QElapsedTimer>
#include <QFile>
#include <QProcess>
#include <QRegularExpression>
#include <QSignalSpy>
#include <QTest>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <unistd.h>
#include <vector>

using namespace delta;
using namespace delta::device;

namespace {

const QString kDrawingJob = QStringLiteral(DELTA_JOBS_DIR "/thesis-drawing.gcode");
const QStringList kStartup{QStringLiteral("M110 N0"), QStringLiteral("M115"),   QStringLiteral("M1100 S1"),
                           QStringLiteral("M115"),    QStringLiteral("M114"),   QStringLiteral("M119"),
                           QStringLiteral("M503"),    QStringLiteral("M154 S1")};
constexpr double kAccelMmPerS2 = 50;     // the firmware's factory M1105 A
constexpr double kTickS = 0.001;         // its control period
const double kCountMm = 163.0 / 10000.0; // one encoder count of runner travel (thesis eq. 6.1)
// deltasim at 20x real time, writing its truth log; the session waits for idle in the robot's time (waitSimulated).
const QStringList kAt20x{QStringLiteral("--speed"), QStringLiteral("20")};
constexpr auto kWithTruth = DeltasimProcess::Logs::ExecutedAndTruth;
constexpr int kNoIdleWait = -1;

// deltasim --truth-log: after its header row, "t x y z countA countB countC cx cy cz eA eB eC pen" every
// 1 ms (the plant's effector and encoders, the firmware's commanded point and errors, pen contact), "byte 0xNN t"
// for each byte >= 0x80 (the header and the pen column are not read).
struct Truth {
    struct Sample {
        double t, x, y, z;
        int counts[3];
        double cx, cy, cz;
        double err[3]; // each runner's set point minus its count, in the firmware
    };
    std::vector<Sample> samples;
    std::vector<std::pair<int, double>> bytes;
    QString path_;
    qint64 offset_ = 0;

    static Truth read(const QString& path) {
        Truth tr;
        tr.path_ = path;
        tr.refresh();
        return tr;
    }
    // Reads what the log gained since the last call (complete lines only).
    void refresh() {
        QFile f(path_);
        if (!f.open(QIODevice::ReadOnly) || !f.seek(offset_))
            return;
        const QByteArray more = f.readAll();
        const qsizetype end = more.lastIndexOf('\n');
        if (end < 0)
            return;
        offset_ += end + 1;
        for (const QByteArray& raw : more.left(end).split('\n')) {
            const QByteArray line = raw.trimmed();
            if (line.startsWith("byte ")) {
                const QList<QByteArray> w = line.split(' ');
                if (w.size() == 3)
                    bytes.push_back({w[1].toInt(nullptr, 16), w[2].toDouble()});
                continue;
            }
            Sample s{};
            if (std::sscanf(line.constData(), "%lf %lf %lf %lf %d %d %d %lf %lf %lf %lf %lf %lf", &s.t, &s.x, &s.y,
                            &s.z, &s.counts[0], &s.counts[1], &s.counts[2], &s.cx, &s.cy, &s.cz, &s.err[0], &s.err[1],
                            &s.err[2]) == 13) {
                samples.push_back(s);
                zMin = std::min(zMin, s.z);
            }
        }
    }
    double zMin = 1e9; // the lowest effector Z so far
    double lastTime() const { return samples.empty() ? 0 : samples.back().t; }
    // The first arrival of `byte` (-1: none).
    double byteAt(int byte) const {
        for (const auto& b : bytes)
            if (b.first == byte)
                return b.second;
        return -1;
    }
    static double dist(const Sample& a, const Sample& b) {
        return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
    }
    static double cdist(const Sample& a, const Sample& b) {
        return std::sqrt((a.cx - b.cx) * (a.cx - b.cx) + (a.cy - b.cy) * (a.cy - b.cy) + (a.cz - b.cz) * (a.cz - b.cz));
    }
    static double lag(const Sample& a) {
        return std::sqrt((a.x - a.cx) * (a.x - a.cx) + (a.y - a.cy) * (a.y - a.cy) + (a.z - a.cz) * (a.z - a.cz));
    }
    // The commanded speed before t: the largest over 10 ms windows, 5 ms apart, in the 50 ms before it.
    double commandedSpeedAt(double t) const {
        double v = 0;
        for (double end = t; end > t - 0.05; end -= 0.005) {
            const size_t i = indexAt(end);
            const size_t j = indexAt(end - 0.01);
            if (i > j && samples[i].t > samples[j].t)
                v = std::max(v, cdist(samples[i], samples[j]) / (samples[i].t - samples[j].t));
        }
        return v;
    }
    // The commanded point's path length from t0 to t1.
    double commandedPathBetween(double t0, double t1) const {
        double d = 0;
        for (size_t i = indexAt(t0); i + 1 < samples.size() && samples[i + 1].t <= t1; ++i)
            d += cdist(samples[i], samples[i + 1]);
        return d;
    }
    size_t indexAt(double t) const {
        size_t i = 0;
        while (i + 1 < samples.size() && samples[i + 1].t <= t)
            ++i;
        return i;
    }
    // The speed over the 20 ms before t.
    double speedAt(double t) const {
        const size_t i = indexAt(t);
        const size_t j = indexAt(t - 0.02);
        return i > j ? dist(samples[i], samples[j]) / (samples[i].t - samples[j].t) : 0;
    }
    // The path length from t0 to t1.
    double pathBetween(double t0, double t1) const {
        double d = 0;
        for (size_t i = indexAt(t0); i + 1 < samples.size() && samples[i + 1].t <= t1; ++i)
            d += dist(samples[i], samples[i + 1]);
        return d;
    }
    // The effector's largest distance from where it was at t0, over [t0, t1], and the largest
    // spread of any column's encoder count.
    void driftBetween(double t0, double t1, double& mm, int& counts) const {
        mm = 0;
        counts = 0;
        const size_t a = indexAt(t0);
        int lo[3], hi[3];
        for (int c = 0; c < 3; ++c)
            lo[c] = hi[c] = samples[a].counts[c];
        for (size_t i = a; i < samples.size() && samples[i].t <= t1; ++i) {
            mm = std::max(mm, dist(samples[i], samples[a]));
            for (int c = 0; c < 3; ++c) {
                lo[c] = std::min(lo[c], samples[i].counts[c]);
                hi[c] = std::max(hi[c], samples[i].counts[c]);
            }
        }
        for (int c = 0; c < 3; ++c)
            counts = std::max(counts, hi[c] - lo[c]);
    }
};

// The job's lines as they go on the wire (comments and blank lines dropped).
QStringList wireLines(const QString& path) {
    QFile f(path);
    QStringList out;
    if (!f.open(QIODevice::ReadOnly))
        return out;
    while (!f.atEnd()) {
        const QByteArray line = f.readLine().trimmed();
        const std::string c = cleanCommand(std::string_view(line.constData(), std::size_t(line.size())));
        if (!c.empty())
            out << QString::fromStdString(c);
    }
    return out;
}

// The executed lines between the job's M1107 S1 and its M400, without deltactl's job count (M1108).
QStringList jobPart(const QStringList& executed) {
    const qsizetype from = executed.indexOf(QStringLiteral("M1107 S1"));
    const qsizetype to = executed.lastIndexOf(QStringLiteral("M400"));
    QStringList out = from >= 0 && to > from ? executed.mid(from + 1, to - from - 1) : QStringList();
    out.removeIf([](const QString& l) { return l.startsWith(QLatin1String("M1108")); });
    return out;
}

// Waits until done() holds, for at least simS seconds of the robot's own (simulated) time, read
// from the truth log, and at least 20 s of the wall clock. On a loaded machine either side can be
// starved: deltasim's clock then lags the wall clock (it says "cannot keep up"), or the host (this
// test, deltactl) reacts late while the simulation runs on at 20x. What the robot does in time is
// checked in its own time on the truth log, never here. A simulation that stopped altogether (no
// simulated time for 60 s) ends the wait.
template <class Done> bool waitSimulated(Truth& tr, double simS, Done done) {
    tr.refresh();
    const double until = tr.lastTime() + simS;
    double lastT = tr.lastTime();
    QElapsedTimer wall, still;
    wall.start();
    still.start();
    for (;;) {
        if (done())
            return true;
        if (tr.lastTime() > until && wall.elapsed() > 20000)
            return false;
        if (tr.lastTime() > lastT) {
            lastT = tr.lastTime();
            still.restart();
        } else if (still.elapsed() > 60000) {
            return false;
        }
        QTest::qWait(25);
        tr.refresh();
    }
}

// Waits until the truth log shows the pen down (at the lowest Z the job reaches, the first
// stroke's) and the effector drawing at over 4 mm/s, after `afterLine` was executed (stroke 2
// starts ~80 s into the job).
bool waitForDrawing(const DeltasimProcess& sim, Truth& tr, const QString& afterLine) {
    return waitSimulated(tr, 400.0, [&] {
        if (tr.samples.size() < 10 || !sim.executedLines().contains(afterLine))
            return false;
        const auto& now = tr.samples.back();
        const auto& before = tr.samples[tr.indexAt(now.t - 0.05)];
        const double v = Truth::dist(now, before) / std::max(1e-6, now.t - before.t);
        return now.z < tr.zMin + 0.05 && std::fabs(now.z - before.z) < 0.01 && v > 4.0;
    });
}

// Starts `deltactl run` of the drawing job on `sim`, its stdout and stderr merged.
bool runDrawing(DeltactlProcess& deltactl, const DeltasimProcess& sim) {
    deltactl.process.setProcessChannelMode(QProcess::MergedChannels);
    deltactl.start({QStringLiteral("run"), QStringLiteral("--port"), sim.linkPath(), kDrawingJob});
    return deltactl.process.waitForStarted(5000);
}

// Waits until the truth log reaches simulated time t.
bool waitForSimTime(Truth& tr, double t) {
    return waitSimulated(tr, std::max(0.0, t - tr.lastTime()) + 1.0, [&] { return tr.lastTime() >= t; });
}

// How far the effector can rest from the commanded point `at` when every runner rests anywhere
// within T counts of its set point (the firmware's in-position window, M1106 T 3; docs/protocol.md):
// the inverse Jacobian over the corners of that cube of runner errors, plus one count of each for
// the encoder's quantisation.
double restBoundMm(const Truth::Sample& at, const double* errCounts = nullptr) {
    const portable::Geometry<double> g = RobotProfile::thesisPrototype().geometry<double>();
    double j[3][3];
    for (int c = 0; c < 3; ++c)
        if (!portable::jacobianRow(g.column[c], at.cx, at.cy, j[c]))
            return 0;
    const double det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1]) -
                       j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0]) +
                       j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
    if (std::fabs(det) < 1e-12)
        return 0;
    double inv[3][3];
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            const int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
            inv[r][c] = (j[r1][c1] * j[r2][c2] - j[r1][c2] * j[r2][c1]) / det;
        }
    const auto norm = [&](const double d[3]) {
        double n2 = 0;
        for (int r = 0; r < 3; ++r) {
            const double v = inv[r][0] * d[0] + inv[r][1] * d[1] + inv[r][2] * d[2];
            n2 += v * v;
        }
        return std::sqrt(n2);
    };
    if (errCounts) {
        const double d[3] = {errCounts[0] * kCountMm, errCounts[1] * kCountMm, errCounts[2] * kCountMm};
        return norm(d);
    }
    const double e = (3 + 1) * kCountMm;
    double worst = 0;
    for (int corner = 0; corner < 8; ++corner) {
        const double d[3] = {corner & 1 ? e : -e, corner & 2 ? e : -e, corner & 4 ? e : -e};
        worst = std::max(worst, norm(d));
    }
    return worst;
}

// What the robot did after the byte `byte` arrived at t0 (settleS later it is at rest):
//  v        the commanded (planned) speed at t0, vTrue the effector's
//  cmdStop  the commanded point's path from t0 on; bound = v²/2a + v·T (one control period)
//  lag      how far the effector was behind the commanded point at t0
//  stop     the effector's net displacement from t0 to rest (<= bound + lag: it ends on the set point)
//  endGap   the effector's distance from the commanded point at rest
//  drift    the effector's largest distance from its rest position over the next 5 s, and the
//           largest spread of an encoder count then
struct StopReport {
    double t0 = 0, v = 0, vTrue = 0, cmdStop = 0, bound = 0, lag = 0, stop = 0, endGap = 0, driftMm = 0, cmdDrift = 0;
    double restBound = 0; // restBoundMm at rest
    double restErr = 0;   // the largest |set point - count| of a runner at rest (counts)
    double errGap = 0;    // the effector's distance from the commanded point those errors make
    int driftCounts = 0;
    QString text() const {
        return QStringLiteral("at %1 s: commanded %2 mm/s (effector %3 mm/s); the commanded point ran %4 mm "
                              "(v^2/2a + v*T = %5 mm); the effector, %6 mm behind it then, %7 mm, and rests %8 mm from "
                              "it (each runner within %12 counts of its set point; in-position bound %11 mm); over the "
                              "next 5 s it moved "
                              "%9 mm, the encoders %10 counts; the runners' errors put it %13 mm away")
            .arg(t0, 0, 'f', 3)
            .arg(v, 0, 'f', 3)
            .arg(vTrue, 0, 'f', 3)
            .arg(cmdStop, 0, 'f', 4)
            .arg(bound, 0, 'f', 4)
            .arg(lag, 0, 'f', 4)
            .arg(stop, 0, 'f', 4)
            .arg(endGap, 0, 'f', 4)
            .arg(driftMm, 0, 'f', 5)
            .arg(driftCounts)
            .arg(restBound, 0, 'f', 4)
            .arg(restErr, 0, 'f', 2)
            .arg(errGap, 0, 'f', 4);
    }
};

StopReport stopAfter(const Truth& tr, int byte, double settleS) {
    StopReport r;
    r.t0 = tr.byteAt(byte);
    r.v = tr.commandedSpeedAt(r.t0);
    r.vTrue = tr.speedAt(r.t0);
    r.cmdStop = tr.commandedPathBetween(r.t0, r.t0 + settleS);
    r.bound = r.v * r.v / (2 * kAccelMmPerS2) + r.v * kTickS;
    const Truth::Sample& at = tr.samples[tr.indexAt(r.t0)];
    const Truth::Sample& rest = tr.samples[tr.indexAt(r.t0 + settleS)];
    r.lag = Truth::lag(at);
    r.stop = Truth::dist(rest, at);
    r.endGap = Truth::lag(rest);
    r.restBound = restBoundMm(rest);
    for (int c = 0; c < 3; ++c)
        r.restErr = std::max(r.restErr, std::fabs(rest.err[c]));
    r.errGap = restBoundMm(rest, rest.err);
    tr.driftBetween(r.t0 + settleS, r.t0 + settleS + 5.0, r.driftMm, r.driftCounts);
    r.cmdDrift = tr.commandedPathBetween(r.t0 + settleS, r.t0 + settleS + 5.0);
    return r;
}

// Empty when the stop is what the firmware promises; else why not. hold: the feed hold
// (decelerates along the path at a); else the quick stop (stops at once).
QString checkStop(const StopReport& r, bool hold) {
    if (r.v < 2.0)
        return QStringLiteral("not stopped in the middle of a drawing move");
    if (r.cmdStop > r.bound + 1e-6)
        return QStringLiteral("the commanded point ran beyond v^2/2a + v*T");
    if (hold && r.cmdStop < 0.8 * r.v * r.v / (2 * kAccelMmPerS2))
        return QStringLiteral("the hold did not decelerate along the path (stopped short)");
    if (!hold && r.cmdStop > 2 * r.v * kTickS + 1e-6)
        return QStringLiteral("the quick stop did not stop at once");
    if (r.stop > r.bound + r.lag + r.restBound)
        return QStringLiteral("the effector ran beyond the commanded stop");
    // At rest the effector is where the firmware's own runner errors put it (set point minus count,
    // through the Jacobian; 0.005 mm apart in the runs measured: the plant's true geometry against
    // the profile's), i.e. nothing moved that the firmware does not see. The errors themselves are
    // the in-position window (M1106 T 3) or, pen down, the bed holding the effector (up to ~5).
    if (std::fabs(r.endGap - r.errGap) > 0.02)
        return QStringLiteral(
                   "the effector rests %1 mm from the commanded point, its runners' errors account for %2 mm")
            .arg(r.endGap)
            .arg(r.errGap);
    return {};
}

// Held: the set point stands still (checked exactly) and the effector with it: no encoder count
// changes over the 5 s (the "< 1 count"; the firmware's in-position standstill,
// docs/protocol.md: its PID no longer hunts against the runners' break-away friction).
QString checkDrift(const StopReport& r) {
    if (r.cmdDrift != 0)
        return QStringLiteral("the commanded point moved %1 mm while held").arg(r.cmdDrift);
    if (r.driftCounts != 0)
        return QStringLiteral("an encoder moved %1 counts while held").arg(r.driftCounts);
    if (r.driftMm > 1e-9)
        return QStringLiteral("the effector moved %1 mm while held").arg(r.driftMm);
    return {};
}

} // namespace

class TstFeedHoldE2e : public QObject {
    Q_OBJECT
private slots:
    void pauseMidDrawingHoldsAndResumeFinishesTheJob() {
        SimSession robot;
        QString error;
        Truth tr = Truth::read(robot.sim.truthLogPath());
        QVERIFY2(robot.start(kAt20x, &error, kWithTruth, kNoIdleWait), qPrintable(error));
        QVERIFY(robot.session.firmware().feedHold);
        QVERIFY(robot.session.protocol()->crcActive());
        QVERIFY(waitSimulated(tr, 5.0, [&] { return robot.session.protocol()->isIdle(); }));

        JobStreamer streamer(&robot.session);
        QSignalSpy pausing(&streamer, &JobStreamer::pausing);
        QSignalSpy paused(&streamer, &JobStreamer::paused);
        QSignalSpy done(&streamer, &JobStreamer::finished);
        QSignalSpy failed(&streamer, &JobStreamer::failed);
        QList<RobotState> states;
        connect(&robot.session, &RobotSession::stateChanged, this, [&](RobotState s) { states << s; });
        QStringList incoming;
        connect(&robot.session, &RobotSession::consoleLine, this, [&](bool outgoing, const QString& t) {
            if (!outgoing)
                incoming << t;
        });
        const Result r = streamer.runFile(kDrawingJob);
        QVERIFY2(r, qPrintable(r.message()));
        // Stroke 2's first drawing line (G1 X30 F1200) is being drawn.
        QVERIFY2(waitForDrawing(robot.sim, tr, QStringLiteral("G1 X30 F1200")),
                 qPrintable(QStringLiteral("job state %1 (%2); executed: %3")
                                .arg(int(streamer.state()))
                                .arg(streamer.failure(), robot.sim.executedLines().join(QLatin1String(" | ")))));
        QVERIFY(streamer.pause());
        QCOMPARE(robot.session.state(), RobotState::Pausing);
        QCOMPARE(pausing.count(), 1);
        // Held within 2 s of the robot's time (the hold itself takes v/a, ~0.1 s).
        QVERIFY(waitSimulated(tr, 2.0, [&] { return streamer.state() == JobStreamer::State::Paused; }));
        QCOMPARE(robot.session.state(), RobotState::Paused);
        const double t0 = tr.byteAt(0x81);
        QVERIFY(t0 > 0);
        QVERIFY(waitForSimTime(tr, t0 + 7.0));
        const StopReport s = stopAfter(tr, 0x81, 2.0);
        if (qEnvironmentVariableIsSet("DELTA_E2E_TRUTH"))
            for (size_t i = tr.indexAt(t0 - 0.1); i < tr.samples.size() && tr.samples[i].t < t0 + 7; i += 4)
                qInfo("%.3f %.4f %.4f %.4f %d %d %d %.4f %.4f %.4f", tr.samples[i].t, tr.samples[i].x, tr.samples[i].y,
                      tr.samples[i].z, tr.samples[i].counts[0], tr.samples[i].counts[1], tr.samples[i].counts[2],
                      tr.samples[i].cx, tr.samples[i].cy, tr.samples[i].cz);
        qInfo("pause %s", qPrintable(s.text()));
        QVERIFY2(checkStop(s, true).isEmpty(), qPrintable(checkStop(s, true)));
        const QString drift = checkDrift(s);
        QVERIFY(streamer.state() == JobStreamer::State::Paused); // still paused

        // The robot reports where it stopped with its held report (not only at M154's next second).
        const qsizetype heldAt = incoming.indexOf(QString::fromLatin1(portable::protocol::kHeld));
        QVERIFY(heldAt >= 0 && heldAt + 1 < incoming.size());
        QVERIFY2(incoming[heldAt + 1].startsWith(QLatin1String("X:")) &&
                     incoming[heldAt + 1].contains(QLatin1String(" Count A:")),
                 qPrintable(incoming[heldAt + 1]));

        QSignalSpy resumed(&streamer, &JobStreamer::resumed);
        QVERIFY(streamer.resume());
        QVERIFY(waitSimulated(tr, 2.0, [&] { return resumed.count() == 1; }));
        QVERIFY(waitSimulated(tr, 600.0, [&] { return done.count() + failed.count() > 0; }));
        QVERIFY2(failed.isEmpty(), qPrintable(streamer.failure()));
        QVERIFY(states.contains(RobotState::Pausing) && states.contains(RobotState::Paused));
        QVERIFY(states.indexOf(RobotState::Pausing) < states.indexOf(RobotState::Paused));
        const QStringList executed = robot.sim.executedLines();
        QCOMPARE(executed.mid(0, kStartup.size()), kStartup);
        QCOMPARE(jobPart(executed), wireLines(kDrawingJob));
        const qsizetype resumedAt = incoming.indexOf(QString::fromLatin1(portable::protocol::kResumed));
        QVERIFY(resumedAt >= 0 && resumedAt + 1 < incoming.size());
        QVERIFY2(incoming[resumedAt + 1].startsWith(QLatin1String("X:")), qPrintable(incoming[resumedAt + 1]));
        // For comparison, the same robot at rest after the job (no hold): its drift over 5 s.
        tr.refresh();
        const double tEnd = tr.lastTime();
        QVERIFY(waitForSimTime(tr, tEnd + 7.0));
        double restMm = 0;
        int restCounts = 0;
        tr.driftBetween(tEnd + 2.0, tEnd + 7.0, restMm, restCounts);
        qInfo("at rest after the job (no hold): over 5 s the effector moved %.5f mm, the encoders %d counts", restMm,
              restCounts);
        QVERIFY2(drift.isEmpty(), qPrintable(drift));
        QCOMPARE(restCounts, 0);
    }

    // Ctrl-Z as a job-control shell delivers it (deltactl in its own process group, this test its
    // parent in the same session: the kernel stops it), and in a group without job control
    // (deltactl in its own session: an orphaned group, where the kernel discards SIGTSTP's stop, as
    // under setsid or a CI runner that detaches): there deltactl keeps running and must keep the
    // robot held until SIGCONT (it resumed at once before, and the test, itself run in an orphaned
    // group by a detached runner, saw deltactl never stop).
    void deltactlCtrlZHoldsTheRobotAndFgResumes_data() {
        QTest::addColumn<bool>("orphaned");
        QTest::newRow("job control") << false;
        QTest::newRow("orphaned group") << true;
    }
    void deltactlCtrlZHoldsTheRobotAndFgResumes() {
        QFETCH(bool, orphaned);
        DeltasimProcess sim;
        QString error;
        Truth tr = Truth::read(sim.truthLogPath());
        QVERIFY2(sim.start(kAt20x, &error, kWithTruth), qPrintable(error));
        DeltactlProcess deltactl(sim.dirPath()); // deltactl's job records: this test's own
        QProcess& ctl = deltactl.process;
        ctl.setChildProcessModifier([orphaned] {
            if (orphaned)
                ::setsid();
            else
                ::setpgid(0, 0);
        });
        QString output;
        connect(&ctl, &QProcess::readyRead, this, [&] { output += QString::fromLocal8Bit(ctl.readAll()); });
        QVERIFY(runDrawing(deltactl, sim));
        const pid_t pid = pid_t(ctl.processId());
        QVERIFY(waitForDrawing(sim, tr, QStringLiteral("G1 X30 F1200")));
        ::kill(-pid, SIGTSTP); // to the job's process group, as the terminal's Ctrl-Z
        QFile stat(QStringLiteral("/proc/%1/stat").arg(pid));
        const auto stopped = [&] {
            if (!stat.open(QIODevice::ReadOnly))
                return false;
            const QByteArray st = stat.readAll();
            stat.close();
            const qsizetype paren = st.lastIndexOf(')');
            return paren > 0 && st.size() > paren + 2 && st[paren + 2] == 'T';
        };
        // deltactl stops itself (state T) once the robot is held (v/a, ~0.1 s of its time); where
        // the system ignores SIGTSTP it says so and stays running.
        if (!orphaned)
            QVERIFY2(waitSimulated(tr, 3.0, stopped), qPrintable(output));
        else
            QVERIFY2(waitSimulated(tr, 3.0, [&] { return output.contains(QLatin1String("not stopped")); }),
                     qPrintable(output));
        QVERIFY(tr.byteAt(0x81) > 0);
        const double t0 = tr.byteAt(0x81);
        QVERIFY(t0 > 0);
        QVERIFY(waitForSimTime(tr, t0 + 7.0));
        QCOMPARE(stopped(), !orphaned);
        QCOMPARE(ctl.state(), QProcess::Running);
        const StopReport s = stopAfter(tr, 0x81, 2.0);
        qInfo("Ctrl-Z %s", qPrintable(s.text()));
        QVERIFY2(checkStop(s, true).isEmpty(), qPrintable(checkStop(s, true)));
        QVERIFY2(checkDrift(s).isEmpty(), qPrintable(checkDrift(s))); // held: the commanded point stood still
        QCOMPARE(tr.byteAt(0x82), -1.0);                              // not resumed before SIGCONT
        ::kill(-pid, SIGCONT);
        QVERIFY2(waitSimulated(tr, 600.0, [&] { return ctl.state() == QProcess::NotRunning; }), qPrintable(output));
        output += QString::fromLocal8Bit(ctl.readAll());
        QVERIFY2(ctl.exitStatus() == QProcess::NormalExit && ctl.exitCode() == 0, qPrintable(output));
        QVERIFY2(output.contains(QRegularExpression(QStringLiteral("held (in|after) source line"))),
                 qPrintable(output));
        QVERIFY(tr.byteAt(0x82) > t0 + 7.0);
        QCOMPARE(jobPart(sim.executedLines()), wireLines(kDrawingJob));
    }

    void abortInCrcFramingStopsWithoutAnError() {
        SimSession robot;
        QString error;
        Truth tr = Truth::read(robot.sim.truthLogPath());
        QVERIFY2(robot.start(kAt20x, &error, kWithTruth, kNoIdleWait), qPrintable(error));
        QVERIFY(robot.session.protocol()->crcActive());
        QVERIFY(waitSimulated(tr, 5.0, [&] { return robot.session.protocol()->isIdle(); }));
        QStringList afterAbort;
        bool aborted = false;
        connect(&robot.session, &RobotSession::consoleLine, this, [&](bool outgoing, const QString& t) {
            if (aborted && !outgoing)
                afterAbort << t;
        });
        JobStreamer streamer(&robot.session);
        QVERIFY(streamer.runFile(kDrawingJob));
        QVERIFY(waitForDrawing(robot.sim, tr, QStringLiteral("G1 X30 F1200")));
        aborted = true;
        QVERIFY(streamer.abort());
        QVERIFY(waitSimulated(tr, 2.0, [&] { return tr.byteAt(0x85) > 0; }));
        const double t0 = tr.byteAt(0x85);
        QVERIFY(waitForSimTime(tr, t0 + 7.0));
        const StopReport s = stopAfter(tr, 0x85, 2.0);
        qInfo("abort %s", qPrintable(s.text()));
        QVERIFY2(checkStop(s, false).isEmpty(), qPrintable(checkStop(s, false)));
        QVERIFY(waitSimulated(tr, 5.0, [&] { return robot.session.protocol()->isIdle(); }));
        for (const QString& line : afterAbort)
            QVERIFY2(!line.startsWith(QLatin1String("Error")), qPrintable(line));
        QVERIFY(afterAbort.contains(QStringLiteral("//action:cancel")));
        QCOMPARE(robot.session.state(), RobotState::Idle);
        // The emergency stop, a bare M112, in CRC framing (Cap:BARE_STOPS): the alarm, no framing
        // Error, no Resend.
        QVERIFY(robot.session.firmware().bareStops);
        afterAbort.clear();
        QVERIFY(robot.session.emergencyStop());
        QVERIFY(waitSimulated(tr, 2.0, [&] { return robot.session.state() == RobotState::Alarm; }));
        QVERIFY(waitForSimTime(tr, tr.lastTime() + 0.5));
        QTest::qWait(200);
        for (const QString& line : afterAbort)
            QVERIFY2(!line.contains(QLatin1String("CRC framing required")) && !line.startsWith(QLatin1String("Resend")),
                     qPrintable(line));
        QVERIFY2(afterAbort.contains(QStringLiteral("Error:ALARM:ESTOP emergency stop (M112)")),
                 qPrintable(afterAbort.join(QLatin1String(" | "))));
    }

    void deltactlCtrlCAbortsStopsAndRestoresPlainFraming() {
        DeltasimProcess sim;
        QString error;
        Truth tr = Truth::read(sim.truthLogPath());
        QVERIFY2(sim.start(kAt20x, &error, kWithTruth), qPrintable(error));
        DeltactlProcess deltactl(sim.dirPath()); // deltactl's job records: this test's own
        QProcess& ctl = deltactl.process;
        QVERIFY(runDrawing(deltactl, sim));
        QVERIFY(waitForDrawing(sim, tr, QStringLiteral("G1 X30 F1200")));
        ::kill(pid_t(ctl.processId()), SIGINT);
        QVERIFY(waitSimulated(tr, 10.0, [&] { return ctl.state() == QProcess::NotRunning; }));
        const QString output = QString::fromLocal8Bit(ctl.readAll());
        QVERIFY2(ctl.exitStatus() == QProcess::NormalExit && ctl.exitCode() == 130, qPrintable(output));
        tr.refresh();
        const double t0 = tr.byteAt(0x85);
        QVERIFY(t0 > 0);
        QVERIFY(waitForSimTime(tr, t0 + 3.0));
        const StopReport s = stopAfter(tr, 0x85, 2.0);
        qInfo("Ctrl-C %s", qPrintable(s.text()));
        QVERIFY2(checkStop(s, false).isEmpty(), qPrintable(checkStop(s, false)));
        const QStringList executed = sim.executedLines();
        QCOMPARE(executed.mid(executed.size() - 2),
                 QStringList({QStringLiteral("M154 S0"), QStringLiteral("M1100 S0")}));
        // The next program finds plain framing: a session connects and runs a command.
        RobotSession next(RobotProfile::thesisPrototype());
        QVERIFY(connectSession(next, sim.linkPath()));
        QVERIFY(waitSimulated(tr, 5.0, [&] { return next.protocol()->isIdle(); }));
        QCOMPARE(next.state(), RobotState::Idle);
    }
};

QTEST_GUILESS_MAIN(TstFeedHoldE2e)
#include "tst_feed_hold_e2e.moc"
