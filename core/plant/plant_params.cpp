// Defaults, key=value reading/writing, validation and seeded perturbation of the plant parameters.
#include "core/plant/plant_params.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace delta::plant {

namespace {

const char* const kColumnNames[kColumns] = {"A", "B", "C"};

// One addressable parameter: its key and where it lives in a Params.
struct Field {
    std::string key;
    double* real = nullptr;
    int* integer = nullptr;
    bool geometry = false;
};

std::vector<Field> fields(Params& p) {
    std::vector<Field> f = {
        {"supplyVoltageV", &p.supplyVoltageV},       {"driverDropV", &p.driverDropV},
        {"gravityMPerS2", &p.gravityMPerS2},         {"subStepS", &p.subStepS},
        {"bedContactZMm", &p.bedContactZMm},         {"servo.minPulseUs", &p.servo.minPulseUs},
        {"servo.maxPulseUs", &p.servo.maxPulseUs},   {"servo.maxAngleDeg", &p.servo.maxAngleDeg},
        {"servo.slewDegPerS", &p.servo.slewDegPerS}, {"servo.initialAngleDeg", &p.servo.initialAngleDeg},
    };
    for (int i = 0; i < kColumns; ++i) {
        const std::string n = std::string(kColumnNames[i]) + ".";
        ColumnParams& c = p.column[i];
        portable::Column<double>& g = p.geometry.column[i];
        const std::vector<Field> col = {
            {n + "armatureResistanceOhm", &c.armatureResistanceOhm},
            {n + "armatureInductanceH", &c.armatureInductanceH},
            {n + "backEmfVsPerRad", &c.backEmfVsPerRad},
            {n + "torqueConstantNmPerA", &c.torqueConstantNmPerA},
            {n + "inertiaKgM2", &c.inertiaKgM2},
            {n + "gearCoulombNm", &c.gearCoulombNm},
            {n + "gearStaticNm", &c.gearStaticNm},
            {n + "gearViscousNmsPerRad", &c.gearViscousNmsPerRad},
            {n + "motorPulleyCircumferenceMm", &c.motorPulleyCircumferenceMm},
            {n + "encoderPulleyCircumferenceMm", &c.encoderPulleyCircumferenceMm},
            {n + "runnerCoulombN", &c.runnerCoulombN},
            {n + "runnerStaticN", &c.runnerStaticN},
            {n + "runnerViscousNsPerMm", &c.runnerViscousNsPerMm},
            {n + "movingMassKg", &c.movingMassKg},
            {n + "encoderCountsPerRev", nullptr, &c.encoderCountsPerRev},
            {n + "encoderSign", nullptr, &c.encoderSign},
            {n + "motorSign", nullptr, &c.motorSign},
            {n + "switchTripDropMm", &c.switchTripDropMm},
            {n + "switchHysteresisMm", &c.switchHysteresisMm},
            {n + "topStopDropMm", &c.topStopDropMm},
            {n + "bottomStopDropMm", &c.bottomStopDropMm},
            {n + "initialDropMm", &c.initialDropMm},
            {n + "axisXMm", &g.axisX, nullptr, true},
            {n + "axisYMm", &g.axisY, nullptr, true},
            {n + "heightMm", &g.heightMm, nullptr, true},
            {n + "linkMm", &g.linkMm, nullptr, true},
            {n + "effectorOffsetXMm", &g.effectorOffsetX, nullptr, true},
            {n + "effectorOffsetYMm", &g.effectorOffsetY, nullptr, true},
        };
        f.insert(f.end(), col.begin(), col.end());
    }
    return f;
}

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos)
        return {};
    const auto e = s.find_last_not_of(" \t\r");
    return s.substr(b, e - b + 1);
}

std::string formatReal(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

} // namespace

Params Params::thesisPrototype() {
    Params p;
    // Geometry of the prototype (thesis §7.1 Matlab listing, cm → mm).
    const double axis[kColumns][2] = {{0, 150}, {135, -80}, {-130, -86}};
    const double height[kColumns] = {520, 520, 510};
    for (int i = 0; i < kColumns; ++i) {
        portable::Column<double>& g = p.geometry.column[i];
        g.axisX = axis[i][0];
        g.axisY = axis[i][1];
        g.heightMm = height[i];
        g.linkMm = 230;
        g.minDropMm = 0;
        g.maxDropMm = 420;
        g.maxTiltRad = 75.0 * 3.141592653589793 / 180.0;
    }
    // Thesis §7.1: columns A and C stopped short by ~4.3 %, B by 0.65 %, blamed on the runners'
    // friction on A and C. Rougher runners there (see docs/deltasim.md for the numbers' reasoning).
    for (int i : {0, 2}) {
        p.column[i].runnerCoulombN = 70.0;
        p.column[i].runnerStaticN = 85.0;
    }
    return p;
}

namespace {
Error paramError(const std::string& file, int line, const std::string& key, std::string why) {
    return {file, line, 0, key, std::move(why)};
}

// validate(), and for a cross-field check the other key involved in `relatedKey` (for the line number).
std::optional<Error> check(const Params& p, const std::string& sourceName, std::string* relatedKey);
} // namespace

std::optional<Error> parseParams(const std::string& text, const std::string& sourceName, Params& params,
                                 bool geometryOnly, std::set<std::string>* keysSet) {
    Params work = params;
    std::map<std::string, Field> byKey;
    for (const Field& f : fields(work))
        byKey.emplace(f.key, f);
    std::map<std::string, int> seenAt;

    std::istringstream in(text);
    std::string raw;
    int lineNo = 0;
    while (std::getline(in, raw)) {
        ++lineNo;
        const auto hash = raw.find('#');
        const std::string line = trim(hash == std::string::npos ? raw : raw.substr(0, hash));
        if (line.empty())
            continue;
        const auto eq = line.find('=');
        if (eq == std::string::npos)
            return paramError(sourceName, lineNo, "", "expected key = value, got '" + line + "'");
        const std::string key = trim(line.substr(0, eq));
        const std::string value = trim(line.substr(eq + 1));
        const auto it = byKey.find(key);
        if (it == byKey.end())
            return paramError(sourceName, lineNo, key, "unknown key");
        if (geometryOnly && !it->second.geometry)
            return paramError(sourceName, lineNo, key,
                              "not a geometry key (a geometry file sets axes, heights, links, effector offsets)");
        if (const auto seen = seenAt.find(key); seen != seenAt.end())
            return paramError(sourceName, lineNo, key,
                              "given twice (first on line " + std::to_string(seen->second) + ")");
        seenAt.emplace(key, lineNo);
        if (value.empty())
            return paramError(sourceName, lineNo, key, "missing value");
        char* end = nullptr;
        errno = 0;
        if (it->second.real) {
            const double v = std::strtod(value.c_str(), &end);
            if (*end != '\0' || errno == ERANGE || !std::isfinite(v))
                return paramError(sourceName, lineNo, key, "'" + value + "' is not a finite number");
            *it->second.real = v;
        } else {
            const long v = std::strtol(value.c_str(), &end, 10);
            if (*end != '\0' || errno == ERANGE || v < -1000000 || v > 1000000)
                return paramError(sourceName, lineNo, key, "'" + value + "' is not an integer");
            *it->second.integer = static_cast<int>(v);
        }
    }
    std::string relatedKey;
    if (auto err = check(work, sourceName, &relatedKey)) {
        // Point at the line that set the offending key, when the file set it.
        if (const auto seen = seenAt.find(err->field); seen != seenAt.end())
            err->line = seen->second;
        else if (const auto related = seenAt.find(relatedKey); related != seenAt.end())
            err->line = related->second;
        return err;
    }
    params = work;
    if (keysSet)
        for (const auto& [key, line] : seenAt)
            keysSet->insert(key);
    return std::nullopt;
}

std::optional<Error> loadParams(const std::string& path, Params& params, bool geometryOnly,
                                std::set<std::string>* keysSet) {
    std::ifstream in(path, std::ios::binary);
    if (!in)
        return paramError(path, 0, "", "cannot open the file");
    std::ostringstream text;
    text << in.rdbuf();
    return parseParams(text.str(), path, params, geometryOnly, keysSet);
}

std::string formatParams(const Params& params) {
    Params copy = params;
    std::ostringstream out;
    for (const Field& f : fields(copy))
        out << f.key << " = " << (f.real ? formatReal(*f.real) : std::to_string(*f.integer)) << '\n';
    return out.str();
}

std::optional<Error> validate(const Params& p, const std::string& sourceName) {
    return check(p, sourceName, nullptr);
}

namespace {
std::optional<Error> check(const Params& p, const std::string& sourceName, std::string* relatedKey) {
    auto fail = [&](const std::string& key, const std::string& why, const std::string& related = {}) {
        if (relatedKey)
            *relatedKey = related;
        return std::optional<Error>(paramError(sourceName, 0, key, why));
    };
    if (!(p.supplyVoltageV > 0))
        return fail("supplyVoltageV", "must be positive");
    if (!(p.driverDropV >= 0 && p.driverDropV < p.supplyVoltageV))
        return fail("driverDropV", "must lie in [0, supplyVoltageV)");
    if (!(p.gravityMPerS2 >= 0))
        return fail("gravityMPerS2", "must not be negative");
    if (!(p.subStepS >= 1e-6 && p.subStepS <= 1e-3))
        return fail("subStepS", "must lie in [1e-6, 1e-3] s (the control tick is 1 ms)");
    if (!(p.servo.maxPulseUs > p.servo.minPulseUs && p.servo.minPulseUs > 0))
        return fail("servo.maxPulseUs", "must exceed servo.minPulseUs, both positive", "servo.minPulseUs");
    if (!(p.servo.maxAngleDeg > 0))
        return fail("servo.maxAngleDeg", "must be positive");
    if (!(p.servo.slewDegPerS > 0))
        return fail("servo.slewDegPerS", "must be positive");
    for (int i = 0; i < kColumns; ++i) {
        const std::string n = std::string(kColumnNames[i]) + ".";
        const ColumnParams& c = p.column[i];
        const struct {
            const char* key;
            double value;
        } positive[] = {
            {"armatureResistanceOhm", c.armatureResistanceOhm},
            {"armatureInductanceH", c.armatureInductanceH},
            {"backEmfVsPerRad", c.backEmfVsPerRad},
            {"torqueConstantNmPerA", c.torqueConstantNmPerA},
            {"inertiaKgM2", c.inertiaKgM2},
            {"motorPulleyCircumferenceMm", c.motorPulleyCircumferenceMm},
            {"encoderPulleyCircumferenceMm", c.encoderPulleyCircumferenceMm},
        };
        for (const auto& v : positive)
            if (!(v.value > 0))
                return fail(n + v.key, "must be positive");
        const struct {
            const char* key;
            double value;
        } nonNegative[] = {
            {"gearCoulombNm", c.gearCoulombNm},   {"gearViscousNmsPerRad", c.gearViscousNmsPerRad},
            {"runnerCoulombN", c.runnerCoulombN}, {"runnerViscousNsPerMm", c.runnerViscousNsPerMm},
            {"movingMassKg", c.movingMassKg},     {"switchHysteresisMm", c.switchHysteresisMm},
        };
        for (const auto& v : nonNegative)
            if (!(v.value >= 0))
                return fail(n + v.key, "must not be negative");
        if (!(c.gearStaticNm >= c.gearCoulombNm))
            return fail(n + "gearStaticNm", "break-away friction must be at least the kinetic gearCoulombNm",
                        n + "gearCoulombNm");
        if (!(c.runnerStaticN >= c.runnerCoulombN))
            return fail(n + "runnerStaticN", "break-away friction must be at least the kinetic runnerCoulombN",
                        n + "runnerCoulombN");
        if (c.encoderCountsPerRev <= 0)
            return fail(n + "encoderCountsPerRev", "must be positive");
        if (c.encoderSign != 1 && c.encoderSign != -1)
            return fail(n + "encoderSign", "must be 1 or -1");
        if (c.motorSign != 1 && c.motorSign != -1)
            return fail(n + "motorSign", "must be 1 or -1");
        if (!(c.topStopDropMm < c.switchTripDropMm))
            return fail(n + "topStopDropMm", "the top hard stop must lie above the switch trip point",
                        n + "switchTripDropMm");
        if (!(c.bottomStopDropMm > c.switchTripDropMm + c.switchHysteresisMm))
            return fail(n + "bottomStopDropMm", "the bottom hard stop must lie below the switch",
                        n + "switchTripDropMm");
        if (!(c.initialDropMm >= c.topStopDropMm && c.initialDropMm <= c.bottomStopDropMm))
            return fail(n + "initialDropMm", "must lie between the hard stops", n + "topStopDropMm");
        const portable::Column<double>& g = p.geometry.column[i];
        if (!(g.linkMm > 0))
            return fail(n + "linkMm", "must be positive");
        if (!(g.heightMm > 0))
            return fail(n + "heightMm", "must be positive");
    }
    portable::ForwardSolver<double> solver(p.geometry);
    if (!solver.valid)
        return fail("A.axisXMm", "the three column axes are collinear");
    return std::nullopt;
}
} // namespace

void perturbGeometry(Params& params, uint64_t seed, double amplitudeMm) {
    // SplitMix64: a tiny, well-mixed, platform-independent generator (Steele et al., 2014).
    uint64_t state = seed;
    auto next = [&state]() {
        uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    };
    auto uniform = [&]() {
        const double unit = static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); // [0, 1)
        return (2.0 * unit - 1.0) * amplitudeMm;
    };
    for (auto& g : params.geometry.column) {
        g.axisX += uniform();
        g.axisY += uniform();
        g.heightMm += uniform();
        g.linkMm += uniform();
    }
}

} // namespace delta::plant
