// Offline PID step tests, relay autotune and sine-sweep frequency response on the plant model (see plant_runs.h).
#include "core/control/plant_runs.h"

#include "core/plant/plant.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace delta::control {

namespace {

void checkConfig(const PlantRunConfig& c) {
    if (c.column < 0 || c.column >= plant::kColumns)
        throw std::invalid_argument("plant run: column must be 0, 1 or 2");
    if (!(c.pid.sampleS > 0) || !(c.durationS > 0) || c.decimation < 1 || !(c.pwmFullScale > 0))
        throw std::invalid_argument("plant run: sample time, duration, decimation and PWM scale must be positive");
}

// Ticks of the plant's sub-step per control tick.
int subStepsPerTick(const plant::Params& p, const PlantRunConfig& c) {
    return std::max(1, int(std::lround(c.pid.sampleS / p.subStepS)));
}

class Loop {
public:
    Loop(const plant::Params& params, const PlantRunConfig& config)
        : plant_(params), config_(config), subSteps_(subStepsPerTick(params, config)) {
        plant_.setDriversEnabled(true);
        for (int c = 0; c < plant::kColumns; ++c)
            plant_.setDuty(c, 0);
    }
    double count() const { return double(plant_.encoderCount(config_.column)); }
    void tick(double outputPwm) {
        plant_.setDuty(config_.column, outputPwm / config_.pwmFullScale);
        for (int i = 0; i < subSteps_; ++i)
            plant_.step();
    }
    long ticks() const { return std::lround(config_.durationS / config_.pid.sampleS); }

private:
    plant::Plant plant_;
    PlantRunConfig config_;
    int subSteps_;
};

void record(StepRecord& r, double t, double sp, double y, double u) {
    r.timeS.push_back(t);
    r.setPoint.push_back(sp);
    r.position.push_back(y);
    r.output.push_back(u);
}

} // namespace

StepRecord runPlantStep(const plant::Params& params, const PidGains& gains, double stepCounts,
                        const PlantRunConfig& config) {
    checkConfig(config);
    Loop loop(params, config);
    Pid pid(gains, config.pid);
    const double start = loop.count();
    pid.reset(start, 0);
    StepRecord r;
    // The sample before the step, so the record shows where it started.
    record(r, -config.pid.sampleS, start, start, 0);
    const double sp = start + stepCounts;
    const long n = loop.ticks();
    for (long k = 0; k <= n; ++k) {
        const double y = loop.count();
        const double u = pid.update(sp, y);
        if (k % config.decimation == 0)
            record(r, double(k) * config.pid.sampleS, sp, y, u);
        loop.tick(u);
    }
    return r;
}

StepRecord runPlantRelay(const plant::Params& params, const RelaySettings& relay, const PlantRunConfig& config) {
    checkConfig(config);
    if (!(relay.relayAmplitudePwm > 0) || relay.hysteresisCounts < 0)
        throw std::invalid_argument("relay: amplitude must be positive and hysteresis not negative");
    Loop loop(params, config);
    const double sp = loop.count();
    double u = relay.biasPwm + relay.relayAmplitudePwm; // start by pushing, as the firmware does
    StepRecord r;
    const long n = loop.ticks();
    for (long k = 0; k <= n; ++k) {
        const double y = loop.count();
        const double e = sp - y;
        if (e > relay.hysteresisCounts)
            u = relay.biasPwm + relay.relayAmplitudePwm;
        else if (e < -relay.hysteresisCounts)
            u = relay.biasPwm - relay.relayAmplitudePwm;
        if (k % config.decimation == 0)
            record(r, double(k) * config.pid.sampleS, sp, y, u);
        loop.tick(u);
    }
    return r;
}

RelayTune relayAutotune(const plant::Params& params, const RelaySettings& relay, const PlantRunConfig& config) {
    RelayTune t;
    t.record = runPlantRelay(params, relay, config);
    // The relay's sign: positive output moves the count up (down the column) for motorSign ×
    // encoderSign = +1; the analysis only needs the amplitude, so the sign does not matter here.
    t.analysis = analyseRelay(t.record.timeS, t.record.position, relay.relayAmplitudePwm, 2, &t.error);
    return t;
}

std::complex<double> plantFrequencyResponse(const plant::Params& params, int column, double omega, double amplitudePwm,
                                            const PlantRunConfig& base, int settleCycles, int measureCycles) {
    PlantRunConfig config = base;
    config.column = column;
    checkConfig(config);
    Loop loop(params, config);
    const double dt = config.pid.sampleS;
    const double period = 2 * std::numbers::pi / omega;
    const long settle = std::lround(settleCycles * period / dt);
    const long measure = std::max(4L, std::lround(measureCycles * period / dt));
    std::vector<double> t, y, u;
    t.reserve(std::size_t(measure));
    for (long k = 0; k < settle + measure; ++k) {
        const double tk = double(k) * dt;
        const double uk = amplitudePwm * std::sin(omega * tk);
        if (k >= settle) {
            t.push_back(tk);
            y.push_back(loop.count());
            u.push_back(uk);
        }
        loop.tick(uk);
    }
    // Remove the linear trend (the integrator's drift from the start-up), then the fundamentals.
    const double nn = double(t.size());
    double st = 0, sy = 0, stt = 0, sty = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
        st += t[i];
        sy += y[i];
        stt += t[i] * t[i];
        sty += t[i] * y[i];
    }
    const double slope = (nn * sty - st * sy) / (nn * stt - st * st);
    const double icpt = (sy - slope * st) / nn;
    std::complex<double> Y = 0, U = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
        const std::complex<double> w = std::polar(1.0, -omega * t[i]);
        Y += (y[i] - (icpt + slope * t[i])) * w;
        U += u[i] * w;
    }
    return Y / U;
}

std::optional<PhasePoint> plantPhasePoint(const plant::Params& params, int column, double amplitudePwm, double phaseRad,
                                          const PlantRunConfig& config, double lo, double hi) {
    auto phase = [&](double w) { return std::arg(plantFrequencyResponse(params, column, w, amplitudePwm, config)); };
    // Phases in (−π, −π/2] while G is in the third quadrant; anything else is outside the bracket.
    const double pLo = phase(lo), pHi = phase(hi);
    if (!(pLo > phaseRad && pHi < phaseRad && pHi < -std::numbers::pi / 2))
        return std::nullopt;
    for (int i = 0; i < 40 && hi / lo > 1.0005; ++i) {
        const double mid = std::sqrt(lo * hi);
        (phase(mid) > phaseRad ? lo : hi) = mid;
    }
    PhasePoint pp;
    pp.omegaRadPerS = std::sqrt(lo * hi);
    const std::complex<double> g = plantFrequencyResponse(params, column, pp.omegaRadPerS, amplitudePwm, config);
    pp.ku = 1.0 / std::abs(g);
    pp.tuS = 2 * std::numbers::pi / pp.omegaRadPerS;
    pp.phaseRad = std::arg(g);
    return pp;
}

} // namespace delta::control
