// Step-response metrics, relay analysis and tuning rules on synthetic signals with closed-form answers.
#include "core/control/autotune.h"
#include "core/control/pid.h"
#include "core/control/step_metrics.h"

#include <QtTest>

#include <cmath>
#include <functional>
#include <numbers>

using namespace delta::control;

class TstControlMetrics : public QObject {
    Q_OBJECT
private slots:
    void firstOrder();
    void secondOrderUnderdamped();
    void criticallyDamped();
    void steadyStateErrorAndDelay();
    void rejectsBadRecords();
    void relayAnalysisOfASineAndATriangle();
    void relayNeedsCycles();
    void tuningRules_data();
    void tuningRules();
    void pidIsFirmwareForm();
};

namespace {
// Samples y(t) at dt over [0, T], with the set point stepping from 0 to `target` at tStep.
StepRecord sample(const std::function<double(double)>& y, double target, double tStep, double T, double dt) {
    StepRecord r;
    for (long i = 0; double(i) * dt <= T + 1e-12; ++i) {
        const double t = double(i) * dt;
        r.timeS.push_back(t);
        r.setPoint.push_back(t >= tStep ? target : 0.0);
        r.position.push_back(t >= tStep ? y(t - tStep) : 0.0);
    }
    return r;
}
} // namespace

void TstControlMetrics::firstOrder() {
    // y = 1000 (1 − e^(−t/τ)): rise 10–90 % = τ ln 9, settling 2 % = τ ln 50, no overshoot, IAE = 1000 τ.
    const double tau = 0.05;
    const StepRecord r = sample([&](double t) { return 1000 * (1 - std::exp(-t / tau)); }, 1000, 0.0, 1.5, 1e-4);
    const auto m = stepMetrics(r);
    QVERIFY(m);
    QVERIFY(m->riseTimeS);
    QVERIFY(m->settlingTimeS);
    QCOMPARE_LT(std::abs(*m->riseTimeS - tau * std::log(9.0)), 1e-5);
    QCOMPARE_LT(std::abs(*m->settlingTimeS - tau * std::log(50.0)), 1e-5);
    QCOMPARE_LT(m->overshootPct, 1e-6);
    QCOMPARE_LT(std::abs(m->iae - 1000 * tau), 0.01);
    QCOMPARE_LT(std::abs(m->steadyStateError), 1e-6);
}

void TstControlMetrics::secondOrderUnderdamped() {
    // ζ = 0.5, ωn = 40 rad/s: overshoot e^(−πζ/√(1−ζ²)) = 16.303 %, peak at π/ωd.
    const double z = 0.5, wn = 40, wd = wn * std::sqrt(1 - z * z), phi = std::acos(z);
    auto y = [&](double t) {
        return 500 * (1 - std::exp(-z * wn * t) * std::sin(wd * t + phi) / std::sqrt(1 - z * z));
    };
    const StepRecord r = sample(y, 500, 0.0, 2.0, 1e-5);
    const auto m = stepMetrics(r);
    QVERIFY(m);
    QCOMPARE_LT(std::abs(m->overshootPct - 100 * std::exp(-std::numbers::pi * z / std::sqrt(1 - z * z))), 1e-3);
    QCOMPARE_LT(std::abs(m->peakTimeS - std::numbers::pi / wd), 2e-5);
    // Settling: the last time the closed form leaves the ±2 % band, found on a fine grid.
    double lastOut = 0;
    for (double t = 0; t < 2.0; t += 1e-7)
        if (std::abs(y(t) / 500 - 1) > 0.02)
            lastOut = t;
    QVERIFY(m->settlingTimeS);
    QCOMPARE_LT(std::abs(*m->settlingTimeS - lastOut), 2e-5);
    // The rise time lies between the times of 10 % and 90 % found the same way.
    double t10 = -1, t90 = -1;
    for (double t = 0; t < 1.0 && t90 < 0; t += 1e-7) {
        if (t10 < 0 && y(t) >= 50)
            t10 = t;
        if (y(t) >= 450)
            t90 = t;
    }
    QVERIFY(m->riseTimeS);
    QCOMPARE_LT(std::abs(*m->riseTimeS - (t90 - t10)), 2e-5);
}

void TstControlMetrics::criticallyDamped() {
    // y = 1 − (1 + ωt) e^(−ωt): IAE = 2/ω per unit step; settling where (1 + x) e^(−x) = 0.02.
    const double w = 25;
    const StepRecord r =
        sample([&](double t) { return 200 * (1 - (1 + w * t) * std::exp(-w * t)); }, 200, 0, 2.0, 1e-5);
    const auto m = stepMetrics(r);
    QVERIFY(m);
    QCOMPARE_LT(std::abs(m->iae - 200 * 2 / w), 1e-3);
    double lo = 1, hi = 20; // bisection on the closed form
    for (int i = 0; i < 100; ++i) {
        const double mid = 0.5 * (lo + hi);
        ((1 + mid) * std::exp(-mid) > 0.02 ? lo : hi) = mid;
    }
    QVERIFY(m->settlingTimeS);
    QCOMPARE_LT(std::abs(*m->settlingTimeS - lo / w), 1e-5);
    QCOMPARE_LT(m->overshootPct, 1e-6);
}

void TstControlMetrics::steadyStateErrorAndDelay() {
    // Gain 0.95 on a step of 1000 counts from 300, starting at 0.2 s: 50 counts short.
    const double tau = 0.02;
    StepRecord r;
    for (long i = 0; i <= 10000; ++i) {
        const double t = double(i) * 1e-4;
        r.timeS.push_back(t);
        r.setPoint.push_back(i >= 2000 ? 1300 : 300);
        r.position.push_back(i >= 2000 ? 300 + 950 * (1 - std::exp(-(t - 0.2) / tau)) : 300);
    }
    const auto m = stepMetrics(r);
    QVERIFY(m);
    QCOMPARE_LT(std::abs(m->stepTimeS - 0.2), 1e-9);
    QCOMPARE_LT(std::abs(m->steadyStateError - 50), 1e-6);
    QCOMPARE_LT(std::abs(*m->riseTimeS - tau * std::log(9.0)), 1e-5);
    QCOMPARE_LT(std::abs(*m->settlingTimeS - tau * std::log(50.0)), 1e-5);
    // IAE: the transient 950 τ plus 50 counts for 0.8 s.
    QCOMPARE_LT(std::abs(m->iae - (950 * tau + 50 * 0.8)), 0.01);
}

void TstControlMetrics::rejectsBadRecords() {
    std::string why;
    StepRecord r;
    r.timeS = {0, 1};
    r.setPoint = {0, 1};
    r.position = {0, 1};
    QVERIFY(!stepMetrics(r, &why));
    QCOMPARE(why, std::string("step record: fewer than 3 samples"));
    r.timeS = {0, 1, 1};
    r.setPoint = {0, 1, 1};
    r.position = {0, 1, 1};
    QVERIFY(!stepMetrics(r, &why));
    QCOMPARE(why, std::string("step record: time does not increase"));
    r.timeS = {0, 1, 2};
    r.position = {5, 5, 5};
    QVERIFY(!stepMetrics(r, &why));
    QCOMPARE(why, std::string("step record: the position did not move"));
    r.position = {5, 5};
    QVERIFY(!stepMetrics(r, &why));
    QCOMPARE(why, std::string("step record: columns of unequal length"));
}

void TstControlMetrics::relayAnalysisOfASineAndATriangle() {
    // A 7 Hz sine of amplitude 12 counts around 4000 with h = 100: Ku = 400/(12π), Tu = 1/7 s.
    std::vector<double> t, y;
    for (double s = 0; s < 2.0; s += 1e-4) {
        t.push_back(s);
        y.push_back(4000 + 12 * std::sin(2 * std::numbers::pi * 7 * s + 0.3));
    }
    auto a = analyseRelay(t, y, 100);
    QVERIFY(a);
    QCOMPARE_LT(std::abs(a->tuS - 1.0 / 7), 1e-5);
    QCOMPARE_LT(std::abs(a->amplitude - 12), 1e-3);
    QCOMPARE_LT(std::abs(a->ku - 400 / (12 * std::numbers::pi)), 1e-3);
    QVERIFY(a->cycles >= 10);
    QCOMPARE_LT(a->periodSpreadPct, 0.1);
    // A triangle wave (what an integrating plant under a relay gives), period 80 ms, amplitude 5.
    t.clear();
    y.clear();
    for (double s = 0; s < 1.0; s += 1e-4) {
        const double ph = std::fmod(s / 0.08, 1.0);
        t.push_back(s);
        y.push_back(ph < 0.5 ? -5 + 20 * ph : 15 - 20 * ph);
    }
    a = analyseRelay(t, y, 50);
    QVERIFY(a);
    QCOMPARE_LT(std::abs(a->tuS - 0.08), 1e-5);
    QCOMPARE_LT(std::abs(a->amplitude - 5), 0.01);
    QCOMPARE_LT(std::abs(a->ku - 200 / (5 * std::numbers::pi)), 0.01);
}

void TstControlMetrics::relayNeedsCycles() {
    std::vector<double> t, y;
    for (double s = 0; s < 0.25; s += 1e-3) {
        t.push_back(s);
        y.push_back(std::sin(2 * std::numbers::pi * 5 * s)); // 1.25 cycles
    }
    std::string why;
    QVERIFY(!analyseRelay(t, y, 10, 0, &why));
    QCOMPARE(why, std::string("relay record: fewer than two full oscillation cycles after the start-up"));
    QVERIFY(!analyseRelay(t, y, 0, 0, &why));
    QCOMPARE(why, std::string("relay record: relay amplitude must be positive"));
}

void TstControlMetrics::tuningRules_data() {
    QTest::addColumn<int>("rule");
    QTest::addColumn<double>("kpPerKu");
    QTest::addColumn<double>("tiPerTu");
    QTest::addColumn<double>("tdPerTu");
    QTest::newRow("Ziegler–Nichols") << int(TuningRule::ZieglerNichols) << 0.6 << 0.5 << 0.125;
    QTest::newRow("Pessen") << int(TuningRule::PessenIntegral) << 0.7 << 0.4 << 0.15;
    QTest::newRow("some overshoot") << int(TuningRule::SomeOvershoot) << 0.33 << 0.5 << 1.0 / 3;
    QTest::newRow("no overshoot") << int(TuningRule::NoOvershoot) << 0.2 << 0.5 << 1.0 / 3;
}

void TstControlMetrics::tuningRules() {
    QFETCH(int, rule);
    QFETCH(double, kpPerKu);
    QFETCH(double, tiPerTu);
    QFETCH(double, tdPerTu);
    const double ku = 3.2, tu = 0.09;
    const PidGains g = tune(TuningRule(rule), ku, tu);
    QCOMPARE_LT(std::abs(g.kp - kpPerKu * ku), 1e-12);
    QCOMPARE_LT(std::abs(g.ki - kpPerKu * ku / (tiPerTu * tu)), 1e-9);
    QCOMPARE_LT(std::abs(g.kd - kpPerKu * ku * tdPerTu * tu), 1e-12);
}

void TstControlMetrics::pidIsFirmwareForm() {
    PidConfig c;
    c.sampleS = 0.001;
    c.derivativeFilterHz = 0;
    Pid pid({2.0, 100.0, 0.01}, c);
    pid.reset(0);
    // First tick on a 10-count error: P 20, I 100·0.001·10 = 1, no derivative kick (measurement constant).
    QCOMPARE_LT(std::abs(pid.update(10, 0) - 21.0), 1e-12);
    // Measurement moves 1 count in a tick: derivative on measurement −0.01 · 1000 = −10.
    QCOMPARE_LT(std::abs(pid.update(10, 1) - (18.0 + 1.9 - 10.0)), 1e-12);
    // Output and integral clamp at the limits (anti-windup).
    for (int i = 0; i < 10000; ++i)
        pid.update(10000, 1);
    QCOMPARE(pid.update(10000, 1), 255.0);
    QCOMPARE(pid.integral(), 255.0);
    // Gain change is bumpless: the integral term is kept.
    pid.setGains({0, 0, 0});
    QCOMPARE(pid.update(1, 1), 255.0);
}

QTEST_MAIN(TstControlMetrics)
#include "tst_control_metrics.moc"
