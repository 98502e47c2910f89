// Marlin's delta geometry (M665, M666, M92) read from its replies and turned into our column-layout profile.
#include "core/profile/marlin_geometry.h"

#include "core/profile/profile_text.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

namespace delta {

namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kHalfPi = kPi / 2;
// Marlin's tower angles (delta.cpp, recalc_delta_settings): A front left, B front right, C at the back.
constexpr double kTowerBaseDeg[3] = {210, 330, 90};

// One of the three commands, with its fields and where they were.
struct Command {
    const char* word;
    std::string required; // field letters that must be there
    std::string allowed;  // further letters accepted and not used
    int line = 0;         // 1-based, 0 while not seen
    std::map<char, double> values;
};

class Reader {
public:
    explicit Reader(std::string source) : source_(std::move(source)) {}

    void readLine(const std::string& raw, int lineNo) {
        // Marlin's M503 puts "echo:" before each line and "; comment" after some; the bare M665 reply has neither.
        size_t start = raw.find_first_not_of(" \t");
        if (start == std::string::npos)
            return;
        if (raw.compare(start, 5, "echo:") == 0)
            start = raw.find_first_not_of(" \t", start + 5);
        if (start == std::string::npos)
            return;
        const size_t end = std::min(raw.find(';', start), raw.size());
        const size_t wordEnd = std::min(raw.find_first_of(" \t", start), end);
        const std::string word = raw.substr(start, wordEnd - start);
        Command* cmd = nullptr;
        for (Command& c : commands_)
            if (word == c.word)
                cmd = &c;
        if (!cmd)
            return; // another setting or a comment: not geometry
        if (cmd->line != 0) {
            add(lineNo, int(start) + 1, word, "reported twice (first on line " + std::to_string(cmd->line) + ")");
            return;
        }
        cmd->line = lineNo;
        readFields(*cmd, raw, wordEnd, end, lineNo);
    }

    // The missing commands and fields, then the values' own limits.
    void finish() {
        for (const Command& c : commands_) {
            if (c.line == 0) {
                add(0, 0, c.word, "not in the reply: the firmware reported no " + std::string(c.word) + " line");
                continue;
            }
            for (char f : c.required)
                if (!c.values.count(f))
                    add(c.line, 0, field(c, f), "missing");
        }
        if (!errors_.empty())
            return;
        positive(m665(), 'L', "the diagonal rod");
        positive(m665(), 'R', "the delta radius");
        positive(m665(), 'H', "the height after homing");
        for (char f : std::string("XYZ")) {
            positive(m92(), f, "steps per mm");
            const double adj = m666().values.at(f);
            if (adj > 0)
                add(m666().line, 0, field(m666(), f),
                    "must be ≤ 0 (Marlin moves the carriage down from its switch by it after homing), got " +
                        text::num(adj));
        }
    }

    MarlinDelta delta() const {
        MarlinDelta d;
        const auto& l = m665().values;
        d.rodMm = l.at('L');
        d.radiusMm = l.at('R');
        d.heightMm = l.at('H');
        for (int i = 0; i < 3; ++i) {
            d.angleTrimDeg[size_t(i)] = l.at("XYZ"[i]);
            d.rodTrimMm[size_t(i)] = l.at("ABC"[i]);
            d.endstopAdjMm[size_t(i)] = m666().values.at("XYZ"[i]);
            d.stepsPerMm[size_t(i)] = m92().values.at("XYZ"[i]);
        }
        return d;
    }

    std::vector<Error>& errors() { return errors_; }

private:
    const Command& m665() const { return commands_[0]; }
    const Command& m666() const { return commands_[1]; }
    const Command& m92() const { return commands_[2]; }

    static std::string field(const Command& c, char f) { return std::string(c.word) + " " + f; }

    void add(int line, int column, const std::string& fieldName, const std::string& why) {
        errors_.push_back({source_, line, column, fieldName, why});
    }

    void readFields(Command& cmd, const std::string& raw, size_t from, size_t end, int lineNo) {
        size_t pos = from;
        while (true) {
            pos = raw.find_first_not_of(" \t", pos);
            if (pos == std::string::npos || pos >= end)
                return;
            const size_t tokenEnd = std::min(raw.find_first_of(" \t", pos), end);
            const std::string token = raw.substr(pos, tokenEnd - pos);
            const int column = int(pos) + 1;
            pos = tokenEnd;
            const char f = token[0];
            const std::string name = std::string(cmd.word) + " " + f;
            if (cmd.required.find(f) == std::string::npos && cmd.allowed.find(f) == std::string::npos) {
                add(lineNo, column, name, "unknown field '" + token + "' (expected " + cmd.required + ")");
                continue;
            }
            const std::string number = token.substr(1);
            char* stop = nullptr;
            const double v = number.empty() ? std::nan("") : std::strtod(number.c_str(), &stop);
            if (number.empty() || stop != number.c_str() + number.size() || !std::isfinite(v)) {
                add(lineNo, column, name, "'" + number + "' is not a number");
                continue;
            }
            if (!cmd.values.emplace(f, v).second)
                add(lineNo, column, name, "given twice");
        }
    }

    void positive(const Command& c, char f, const char* what) {
        const double v = c.values.at(f);
        if (!(v > 0))
            add(c.line, 0, field(c, f), std::string(what) + " must be positive, got " + text::num(v));
    }

    std::string source_;
    std::vector<Error> errors_;
    std::array<Command, 3> commands_{Command{"M665", "LRHXYZABC", "SB", 0, {}}, Command{"M666", "XYZ", "", 0, {}},
                                     Command{"M92", "XYZ", "E", 0, {}}};
};

} // namespace

std::array<TowerXY, 3> marlinTowers(const MarlinDelta& d) {
    std::array<TowerXY, 3> t{};
    for (int i = 0; i < 3; ++i) {
        // DELTA_RADIUS_TRIM_TOWER (a per-tower radius trim) is compiled in and never reported: taken as 0, its default.
        const double a = (kTowerBaseDeg[i] + d.angleTrimDeg[size_t(i)]) * kPi / 180;
        t[size_t(i)] = {d.radiusMm * std::cos(a), d.radiusMm * std::sin(a)};
    }
    return t;
}

double marlinHomeCarriageMm(const MarlinDelta& d, int tower) {
    const double rod = d.rodMm + d.rodTrimMm[size_t(tower)];
    return d.heightMm + std::sqrt(std::max(0.0, rod * rod - d.radiusMm * d.radiusMm));
}

double marlinPrintableRadiusMm(const MarlinDelta& d, const MarlinAssumptions& a) {
    // Marlin does not report DELTA_PRINTABLE_RADIUS. Unset, we take (√3 − 1)·R: the radius at which the rod of the
    // tower opposite the effector spans √3·R, the distance between two towers, so that no rod is asked to reach
    // further across the robot than from one tower to the next. For the transcript's R 124 that is 90.8 mm (its
    // build has 90); a user who knows the firmware's value sets it (deltactl --printable-radius).
    return a.printableRadiusMm ? *a.printableRadiusMm : (std::sqrt(3.0) - 1) * d.radiusMm;
}

RobotProfile marlinProfile(const MarlinDelta& d, const MarlinAssumptions& a) {
    RobotProfile p;
    p.name =
        "Marlin delta (M665 L" + text::num(d.rodMm) + " R" + text::num(d.radiusMm) + " H" + text::num(d.heightMm) + ")";
    // Marlin stops no move below Z 0 of its own accord only with its software endstops; the bed is our floor.
    p.minZMm = 0;
    p.wrist.reset(); // a stock Marlin delta has no wrist and no gripper command (M280 is unknown to it)
    const double printable = marlinPrintableRadiusMm(d, a);
    const std::array<TowerXY, 3> towers = marlinTowers(d);
    for (int i = 0; i < kColumnCount; ++i) {
        ColumnProfile& c = p.columns[size_t(i)];
        const double rod = d.rodMm + d.rodTrimMm[size_t(i)];
        c.axisXMm = towers[size_t(i)].xMm;
        c.axisYMm = towers[size_t(i)].yMm;
        c.linkMm = rod;
        // Marlin's R is already the distance the rods bridge with the effector centred (tower less effector and
        // carriage offsets), so the joint offsets are folded into the axis: effector offsets 0.
        c.effectorOffsetXMm = 0;
        c.effectorOffsetYMm = 0;
        // Drop 0 is the carriage where G28 leaves it: above that is the |M666| back-off up to the switch, which
        // Marlin itself never plans into (its soft endstop caps Z at H), so our travel starts there too.
        c.heightMm = marlinHomeCarriageMm(d, i);
        c.minDropMm = 0;
        c.countsPerMm = d.stepsPerMm[size_t(i)];
        c.direction = 1; // Marlin's count is (heightMm − drop) × steps: see marlinCountFromDrop
        // The reach: the region where every rod's horizontal span lies in [R − P, R + P] (P the printable radius)
        // holds the whole circle of radius P about the centre (a point at distance ≤ P from the centre is within
        // R ± P of every tower). Between the towers' directions it reaches up to about 1.2·P: there Marlin clamps a
        // target to its printable radius without a word, and the position read back (M114) shows it.
        c.maxTiltRad = std::asin(std::min(1.0, (d.radiusMm + printable) / rod));
        c.minTiltRad = std::asin(std::clamp((d.radiusMm - printable) / rod, 0.0, 1.0));
        // The tower's length is not reported: the travel is made long enough for the lowest carriage the reach
        // allows on the bed (tilted as far as allowed, effector at Z 0), so the bed and the tilt limit, not a
        // guessed tower length, bound the workspace.
        const double lowestTilt = std::min(c.maxTiltRad, kHalfPi - p.singularityMarginRad);
        c.maxDropMm = c.heightMm - p.minZMm - rod * std::cos(lowestTilt);
    }
    return p;
}

MarlinDeltaRead readMarlinDelta(const std::vector<std::string>& lines, const std::string& source) {
    Reader r(source);
    for (size_t k = 0; k < lines.size(); ++k)
        r.readLine(lines[k], int(k) + 1);
    r.finish();
    MarlinDeltaRead out;
    if (r.errors().empty())
        out.delta = r.delta();
    else
        out.errors = std::move(r.errors());
    return out;
}

MarlinProfileRead profileFromMarlin(const std::vector<std::string>& lines, const MarlinAssumptions& a,
                                    const std::string& source) {
    MarlinProfileRead out;
    MarlinDeltaRead read = readMarlinDelta(lines, source);
    if (!read.delta) {
        out.errors = std::move(read.errors);
        return out;
    }
    if (a.printableRadiusMm && !(*a.printableRadiusMm > 0)) {
        out.errors.push_back(
            {source, 0, 0, "printable radius", "must be positive, got " + text::mm(*a.printableRadiusMm)});
        return out;
    }
    RobotProfile p = marlinProfile(*read.delta, a);
    for (Error e : validate(p)) {
        e.file = source;
        out.errors.push_back(std::move(e));
    }
    if (!out.errors.empty())
        return out;
    out.profile = std::move(p);
    out.delta = read.delta;
    return out;
}

double marlinCountFromDrop(const RobotProfile& p, int column, double dropMm) {
    const ColumnProfile& c = p.columns[size_t(column)];
    return (c.heightMm - dropMm) * c.countsPerMm;
}

double marlinDropFromCount(const RobotProfile& p, int column, double count) {
    const ColumnProfile& c = p.columns[size_t(column)];
    return c.heightMm - count / c.countsPerMm;
}

} // namespace delta
