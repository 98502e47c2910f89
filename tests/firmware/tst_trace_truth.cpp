// The trace (M1109) against the simulated robot's truth: the thesis drawing job on the thesis plant (the firmware
// core in process, simulated time), traced at 200 Hz; each sample's forward kinematics of its counts against the
// plant's true effector at the sample's tick, within a bound derived from the encoder and the link geometry.
//
// The bound, per sample. A column's drop as the firmware knows it, count / K (K = 10000/163 counts per mm), differs
// from the runner's true drop by
//   - the encoder's quantisation: the plant counts ⌊drop · K⌋, so count / K lies up to one count (1/K =
//     0.0163 mm) below the true drop, and the homing zero was taken on a count too: together within ±1 count;
//   - the homing zero's place: G28 zeroes the count at the tick its debounce (two ticks open) sees the switch, the
//     runner then 1 to 2 ticks past the trip point at the slow homing speed (M1105 L, 2 mm/s: up to 0.004 mm).
// So each column's drop error lies in [-1/K, 1/K + 2 · L · 1 ms]. Through the links that becomes an effector error
// J · δ (J = ∂p/∂drop, the forward kinematics' Jacobian at the sample, taken by central differences): the bound is
// the largest |J · δ| over the corners of that box (|J · δ| is convex in δ), plus 1 µm for the Jacobian's
// linearisation over a count (its change across 0.02 mm is far below that). The firmware's nominal geometry is
// the plant's true geometry here (checked): a geometry error would add to it.
#include <QtTest>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/portable/delta_kinematics.h"
#include "core/portable/protocol.h"
#include "firmware/core/firmware.h"
#include "plant_session.h"

using delta::fw::test::PlantSession;
namespace protocol = delta::portable::protocol;
using Geometry = delta::portable::Geometry<double>;
using P3 = std::array<double, 3>;

namespace {

struct Truth {
    P3 effector;
    double dropMm[3];
};

struct Sample {
    long k = 0;         // unwrapped number
    long count[3] = {}; // the line's counts
    uint32_t tick = 0;  // the firmware's tick when the line appeared
};

// The firmware's nominal geometry in double (the host's view: what FK of a trace uses).
Geometry nominalGeometry(const delta::fw::Settings& s) {
    Geometry g;
    for (int i = 0; i < 3; ++i) {
        const delta::fw::ColumnSettings& c = s.column[i];
        g.column[i].axisX = c.axisX;
        g.column[i].axisY = c.axisY;
        g.column[i].heightMm = c.heightMm;
        g.column[i].linkMm = c.linkMm;
    }
    return g;
}

bool forward(const delta::portable::ForwardSolver<double>& fk, const double drop[3], P3& p) {
    return fk.solve(drop, p[0], p[1], p[2]);
}

double norm(const P3& a) {
    return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

// The bound above at drops `drop`: max over the corners of [lo, hi]³ of |J · δ|, plus 1 µm.
double bound(const delta::portable::ForwardSolver<double>& fk, const double drop[3], double lo, double hi) {
    double jac[3][3]; // jac[axis][column]
    const double h = 1e-4;
    for (int c = 0; c < 3; ++c) {
        double up[3] = {drop[0], drop[1], drop[2]}, down[3] = {drop[0], drop[1], drop[2]};
        up[c] += h;
        down[c] -= h;
        P3 pu{}, pd{};
        if (!forward(fk, up, pu) || !forward(fk, down, pd))
            return -1;
        for (int a = 0; a < 3; ++a)
            jac[a][c] = (pu[a] - pd[a]) / (2 * h);
    }
    double worst = 0;
    for (int corner = 0; corner < 8; ++corner) {
        P3 e{};
        for (int c = 0; c < 3; ++c) {
            const double d = (corner >> c) & 1 ? hi : lo;
            for (int a = 0; a < 3; ++a)
                e[a] += jac[a][c] * d;
        }
        worst = std::max(worst, norm(e));
    }
    return worst + 1e-3;
}

// The job's lines (comments and blank lines dropped).
std::vector<std::string> jobLines(const std::string& path) {
    std::ifstream f(path);
    std::vector<std::string> out;
    std::string l;
    while (std::getline(f, l)) {
        const size_t semi = l.find(';');
        if (semi != std::string::npos)
            l.resize(semi);
        while (!l.empty() && (l.back() == ' ' || l.back() == '\r'))
            l.pop_back();
        if (!l.empty())
            out.push_back(l);
    }
    return out;
}

} // namespace

class TstTraceTruth : public QObject {
    Q_OBJECT
private slots:
    // The thesis drawing job at the factory limits (6 mm/s) and at 9 mm/s (M1105 V9 R9), traced at
    // 200 Hz: every sample arrives (an unpaced link), at tick k·5 after the first, and FK of its
    // counts is within the bound of the plant's true effector at that tick.
    void traceAgreesWithTheTruth_data() {
        QTest::addColumn<QString>("limits");
        QTest::newRow("factory limits") << QString();
        QTest::newRow("9 mm/s") << QStringLiteral("M1105 V9 R9");
    }
    void traceAgreesWithTheTruth() {
        QFETCH(QString, limits);
        PlantSession s;
        const delta::fw::Firmware& fw = s.robot.firmware();
        const delta::plant::Params& truthParams = s.robot.plant().params();
        const Geometry nominal = nominalGeometry(fw.settings());
        for (int c = 0; c < 3; ++c) {
            const auto& t = truthParams.geometry.column[c];
            const auto& n = nominal.column[c];
            QVERIFY(std::fabs(t.axisX - n.axisX) < 1e-4 && std::fabs(t.axisY - n.axisY) < 1e-4);
            QVERIFY(std::fabs(t.heightMm - n.heightMm) < 1e-4 && std::fabs(t.linkMm - n.linkMm) < 1e-4);
            QVERIFY(std::fabs(s.robot.plant().countsPerMm(c) - fw.settings().column[c].countsPerMm) < 1e-3);
        }
        const delta::portable::ForwardSolver<double> fk(nominal);

        QVERIFY(s.home());
        if (!limits.isEmpty())
            QVERIFY(s.command(limits.toStdString()).find("Error") == std::string::npos);
        std::vector<std::string> job = jobLines(std::string(DELTA_SOURCE_DIR) + "/resources/jobs/thesis-drawing.gcode");
        QVERIFY(job.size() > 10);
        job.erase(job.begin(), job.begin() + 3); // G21 G90 G28: homed above

        std::map<uint32_t, Truth> truth;
        std::vector<Sample> samples;
        size_t scanned = s.out.size();
        int lastSeq = -1;
        long k = -1;
        s.everyMs = [&] {
            Truth t;
            const delta::plant::Vec3 e = s.robot.effectorMm();
            t.effector = {e.x, e.y, e.z};
            for (int c = 0; c < 3; ++c)
                t.dropMm[c] = s.robot.runnerDropMm(c);
            truth[fw.ticks()] = t;
            size_t end;
            while ((end = s.out.find('\n', scanned)) != std::string::npos) {
                const std::string line = s.out.substr(scanned, end - scanned);
                scanned = end + 1;
                if (line.rfind(protocol::kTracePrefix, 0) != 0)
                    continue;
                Sample smp;
                long err[3];
                const int seq = std::stoi(line.substr(2, 2), nullptr, 16);
                if (std::sscanf(line.c_str() + 4, " %ld %ld %ld %ld %ld %ld", &smp.count[0], &smp.count[1],
                                &smp.count[2], &err[0], &err[1], &err[2]) != 6)
                    continue;
                k = lastSeq < 0 ? seq : k + (seq - lastSeq + 256) % 256;
                lastSeq = seq;
                smp.k = k;
                smp.tick = fw.ticks();
                samples.push_back(smp);
            }
        };
        const std::string echo = s.command("M1109 S200");
        QVERIFY2(echo.find(std::string(protocol::kTracePeriodReply) + "5\n") != std::string::npos, echo.c_str());
        std::string all;
        for (const std::string& l : job)
            all += l + "\n";
        const size_t from = s.out.size();
        s.robot.write(all); // 16 lines: the receive ring holds them all
        auto oks = [&] {
            size_t n = 0;
            for (size_t p = s.out.find("\nok", from - 1); p != std::string::npos; p = s.out.find("\nok", p + 1))
                ++n;
            return n;
        };
        for (double t = 0; t < 600 && !(oks() >= job.size() && fw.motionDone()); t += 0.1)
            s.step(0.1);
        s.step(0.5);
        QCOMPARE(oks(), job.size());
        const size_t refused = s.out.find("Error", from);
        QVERIFY2(refused == std::string::npos, s.out.substr(std::min(refused, s.out.size()), 200).c_str());
        s.everyMs = nullptr;
        QVERIFY(fw.motionDone());

        QVERIFY2(samples.size() > 1000, std::to_string(samples.size()).c_str());
        QCOMPARE(samples.front().k, 0L);
        const double countMm = 1.0 / fw.settings().column[0].countsPerMm;
        const double lo = -countMm;
        const double hi = countMm + 2 * fw.settings().homingSlowMmPerS * 0.001;
        double worstError = 0, worstBound = 0, worstSlack = 1e9, worstDropError = 0;
        size_t drawing = 0;
        for (size_t i = 0; i < samples.size(); ++i) {
            const Sample& smp = samples[i];
            QCOMPARE(smp.k, static_cast<long>(i)); // none lost
            QCOMPARE(smp.tick, samples.front().tick + 5u * static_cast<uint32_t>(i));
            const auto at = truth.find(smp.tick);
            QVERIFY(at != truth.end());
            double drop[3];
            for (int c = 0; c < 3; ++c) {
                drop[c] = static_cast<double>(smp.count[c]) * countMm;
                const double de = drop[c] - at->second.dropMm[c];
                worstDropError = std::max(worstDropError, std::fabs(de));
                QVERIFY2(de >= lo - 1e-9 && de <= hi + 1e-9,
                         qPrintable(QStringLiteral("sample %1 column %2: drop error %3 mm outside [%4, %5]")
                                        .arg(i)
                                        .arg(c)
                                        .arg(de)
                                        .arg(lo)
                                        .arg(hi)));
            }
            P3 p{};
            QVERIFY(forward(fk, drop, p));
            const P3 d{p[0] - at->second.effector[0], p[1] - at->second.effector[1], p[2] - at->second.effector[2]};
            const double error = norm(d);
            const double b = bound(fk, drop, lo, hi);
            QVERIFY(b > 0);
            QVERIFY2(error <= b, qPrintable(QStringLiteral("sample %1: |FK - truth| %2 mm > bound %3 mm at (%4 %5 %6)")
                                                .arg(i)
                                                .arg(error)
                                                .arg(b)
                                                .arg(p[0])
                                                .arg(p[1])
                                                .arg(p[2])));
            worstError = std::max(worstError, error);
            worstBound = std::max(worstBound, b);
            worstSlack = std::min(worstSlack, b - error);
            drawing += at->second.effector[2] < 0.05;
        }
        QVERIFY(drawing > 100); // the pen was down for part of it
        qInfo("%zu samples (%zu drawing): |FK(trace) - truth| max %.4f mm, bound max %.4f mm, least slack %.4f mm; "
              "drop error max %.4f mm (box %.4f..%.4f)",
              samples.size(), drawing, worstError, worstBound, worstSlack, worstDropError, lo, hi);
    }
};

QTEST_APPLESS_MAIN(TstTraceTruth)
#include "tst_trace_truth.moc"
