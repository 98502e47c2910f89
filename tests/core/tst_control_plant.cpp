// Offline experiments on the plant model: PID step tests give sane metrics, and relay autotune finds Ku within 10 % of
// the plant's sine-sweep frequency response.
#include "core/control/autotune.h"
#include "core/control/plant_runs.h"
#include "core/plant/plant_params.h"

#include <QtTest>

#include <cmath>
#include <numbers>

using namespace delta::control;

class TstControlPlant : public QObject {
    Q_OBJECT
private slots:
    void stepTestSettles();
    void higherGainRisesFaster();
    void autotuneMatchesFrequencyResponse_data();
    void autotuneMatchesFrequencyResponse();
    void runsAreDeterministic();
};

namespace {
PlantRunConfig config(int column, double durationS) {
    PlantRunConfig c;
    c.column = column;
    c.durationS = durationS;
    return c;
}
} // namespace

void TstControlPlant::stepTestSettles() {
    const auto params = delta::plant::Params::thesisPrototype();
    const StepRecord r = runPlantStep(params, {3.0, 10.0, 0.05}, 600, config(1, 3.0));
    const auto m = stepMetrics(r);
    QVERIFY(m);
    qInfo("B, Kp 3 Ki 10 Kd 0.05, 600 counts: rise %.3f s, overshoot %.1f %%, settling %.3f s, sse %.1f, IAE %.1f",
          m->riseTimeS.value_or(-1), m->overshootPct, m->settlingTimeS.value_or(-1), m->steadyStateError, m->iae);
    QVERIFY(m->riseTimeS);
    QVERIFY(*m->riseTimeS > 0.005 && *m->riseTimeS < 1.0);
    QCOMPARE_LT(std::abs(m->steadyStateError), 5.0);
    QCOMPARE_LT(m->overshootPct, 20.0);
    QVERIFY(m->settlingTimeS && *m->settlingTimeS < 3.0);
    QCOMPARE(r.output.size(), r.size());
}

void TstControlPlant::higherGainRisesFaster() {
    const auto params = delta::plant::Params::thesisPrototype();
    const auto slow = stepMetrics(runPlantStep(params, {0.3, 0, 0}, 600, config(1, 2.0)));
    const auto fast = stepMetrics(runPlantStep(params, {1.5, 0, 0}, 600, config(1, 2.0)));
    QVERIFY(slow && fast && slow->riseTimeS && fast->riseTimeS);
    QCOMPARE_LT(*fast->riseTimeS, *slow->riseTimeS);
}

void TstControlPlant::autotuneMatchesFrequencyResponse_data() {
    QTest::addColumn<int>("column");
    QTest::addColumn<double>("amplitude");
    QTest::addColumn<double>("hysteresis");
    QTest::newRow("A h150 e5") << 0 << 150.0 << 5.0;
    QTest::newRow("B h150 e5") << 1 << 150.0 << 5.0;
    QTest::newRow("B h150 e15") << 1 << 150.0 << 15.0;
    QTest::newRow("C h150 e5") << 2 << 150.0 << 5.0;
}

// The plant's phase crossover (−180°) lies near 250 rad/s, where its response to even the full
// PWM is below one encoder count: a relay without hysteresis only chatters at ±1 count there.
// With hysteresis ε the relay oscillates where arg G = −180° + asin(ε/a) (Åström–Hägglund's
// describing function) and Ku = 4h/(πa) claims |G| = 1/Ku at that frequency. The check, against
// the plant's sine-sweep response at the relay's fundamental amplitude 4h/π and at the relay's
// frequency 2π/Tu: 1/|G| within 10 % of Ku, and the phase within 10° of the predicted one.
void TstControlPlant::autotuneMatchesFrequencyResponse() {
    QFETCH(int, column);
    QFETCH(double, amplitude);
    QFETCH(double, hysteresis);
    const auto params = delta::plant::Params::thesisPrototype();
    RelaySettings relay;
    relay.relayAmplitudePwm = amplitude;
    relay.hysteresisCounts = hysteresis;
    const RelayTune tune = relayAutotune(params, relay, config(column, 4.0));
    QVERIFY2(tune.analysis, tune.error.c_str());
    const RelayAnalysis& a = *tune.analysis;
    QVERIFY(a.amplitude > hysteresis);
    const double predictedDeg = -180.0 + std::asin(hysteresis / a.amplitude) * 180 / std::numbers::pi;
    const double omega = 2 * std::numbers::pi / a.tuS;
    const std::complex<double> g =
        plantFrequencyResponse(params, column, omega, 4 * amplitude / std::numbers::pi, config(column, 1.0));
    const double sweepKu = 1.0 / std::abs(g);
    const double sweepDeg = std::arg(g) * 180 / std::numbers::pi;
    qInfo("column %c: relay Ku %.3f PWM/count, Tu %.4f s (a %.1f counts, %d cycles); sine sweep at %.1f rad/s: "
          "1/|G| %.3f, phase %.1f deg (predicted %.1f)",
          'A' + column, a.ku, a.tuS, a.amplitude, a.cycles, omega, sweepKu, sweepDeg, predictedDeg);
    QCOMPARE_LT(std::abs(a.ku / sweepKu - 1.0), 0.10);
    QCOMPARE_LT(std::abs(sweepDeg - predictedDeg), 10.0);
}

void TstControlPlant::runsAreDeterministic() {
    const auto params = delta::plant::Params::thesisPrototype();
    const StepRecord a = runPlantStep(params, {0.8, 2, 0.01}, 300, config(0, 0.3));
    const StepRecord b = runPlantStep(params, {0.8, 2, 0.01}, 300, config(0, 0.3));
    QCOMPARE(a.position, b.position);
    QCOMPARE(a.output, b.output);
}

QTEST_MAIN(TstControlPlant)
#include "tst_control_plant.moc"
