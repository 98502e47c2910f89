// JSON load/save of a RobotProfile (schema version 1, units in the key names); every problem reported with its place.
#include "core/base/atomic_file.h"
#include "core/profile/robot_profile.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

namespace delta {

namespace {

using Json = nlohmann::json;
using OrderedJson = nlohmann::ordered_json;

constexpr double kPi = 3.141592653589793;
double degToRad(double deg) {
    return deg * (kPi / 180.0);
}

// Degrees for the file such that degToRad(result) == rad exactly: a short decimal when one round
// trips (75, not 74.99999999999999), else the nearest double that does.
double radToDegForJson(double rad) {
    const double d = rad * (180.0 / kPi);
    for (double scale : {1.0, 1e3, 1e6, 1e9, 1e12}) {
        const double candidate = std::round(d * scale) / scale;
        if (degToRad(candidate) == rad)
            return candidate;
    }
    double up = d, down = d;
    for (int i = 0; i < 8; ++i) {
        if (degToRad(up) == rad)
            return up;
        if (degToRad(down) == rad)
            return down;
        up = std::nextafter(up, HUGE_VAL);
        down = std::nextafter(down, -HUGE_VAL);
    }
    return d;
}

std::string typeName(const Json& v) {
    if (v.is_null())
        return "null";
    if (v.is_boolean())
        return "a boolean";
    if (v.is_string())
        return "a string";
    if (v.is_array())
        return "an array";
    if (v.is_object())
        return "an object";
    return "a number";
}

// Reads the fields of one JSON object, recording every missing, mistyped or unknown key.
class ObjectReader {
public:
    ObjectReader(const Json& obj, std::string where, std::vector<ProfileError>& errors, const char* noun = "field")
        : obj_(obj), where_(std::move(where)), errors_(errors), noun_(noun) {}

    void number(const char* key, double& out, bool degrees = false) {
        const Json* v = find(key);
        if (!v)
            return;
        if (!v->is_number()) {
            error(std::string("field '") + key + "' must be a number, got " + typeName(*v), key);
            return;
        }
        const double d = v->get<double>();
        out = degrees ? degToRad(d) : d;
    }
    void integer(const char* key, int& out) {
        const Json* v = find(key);
        if (!v)
            return;
        if (!v->is_number_integer()) {
            error(std::string("field '") + key + "' must be an integer, got " +
                      (v->is_number() ? v->dump() : typeName(*v)),
                  key);
            return;
        }
        const auto i = v->get<long long>();
        if (i < -1000000 || i > 1000000) {
            error(std::string("field '") + key + "' is out of range: " + v->dump(), key);
            return;
        }
        out = int(i);
    }
    void string(const char* key, std::string& out) {
        const Json* v = find(key);
        if (!v)
            return;
        if (!v->is_string()) {
            error(std::string("field '") + key + "' must be a string, got " + typeName(*v), key);
            return;
        }
        out = v->get<std::string>();
    }
    // The value of an object-valued key (nullptr, with an error, if missing or not an object;
    // nullptr without an error when null and nullable).
    const Json* object(const char* key, bool nullable = false) {
        const Json* v = find(key);
        if (!v)
            return nullptr;
        if (nullable && v->is_null())
            return nullptr;
        if (!v->is_object()) {
            error(std::string(noun_) + " '" + key + "' must be an object" + (nullable ? " or null" : "") + ", got " +
                      typeName(*v),
                  key);
            return nullptr;
        }
        return v;
    }
    // Unknown keys are typos until proven otherwise: refuse them.
    void rejectUnknown() {
        for (auto it = obj_.begin(); it != obj_.end(); ++it)
            if (!known_.count(it.key()))
                error(std::string("unknown ") + noun_ + " '" + it.key() + "'", it.key());
    }
    void error(std::string message, std::string field) {
        errors_.push_back({where_, std::move(message), std::move(field)});
    }

private:
    const Json* find(const char* key) {
        known_.insert(key);
        const auto it = obj_.find(key);
        if (it == obj_.end()) {
            error(std::string("missing ") + noun_ + " '" + key + "'", key);
            return nullptr;
        }
        return &*it;
    }

    const Json& obj_;
    std::string where_;
    std::vector<ProfileError>& errors_;
    const char* noun_;
    std::set<std::string> known_;
};

void readColumn(const Json& obj, const std::string& where, ColumnProfile& c, std::vector<ProfileError>& errors) {
    ObjectReader r(obj, where, errors);
    r.number("axisXMm", c.axisXMm);
    r.number("axisYMm", c.axisYMm);
    r.number("heightMm", c.heightMm);
    r.number("linkMm", c.linkMm);
    r.number("effectorOffsetXMm", c.effectorOffsetXMm);
    r.number("effectorOffsetYMm", c.effectorOffsetYMm);
    r.number("minDropMm", c.minDropMm);
    r.number("maxDropMm", c.maxDropMm);
    r.number("countsPerMm", c.countsPerMm);
    r.integer("direction", c.direction);
    r.number("minTiltDeg", c.minTiltRad, true);
    r.number("maxTiltDeg", c.maxTiltRad, true);
    r.rejectUnknown();
}

void readWrist(const Json& obj, const std::string& where, WristProfile& w, std::vector<ProfileError>& errors) {
    ObjectReader r(obj, where, errors);
    r.number("a1Mm", w.a1Mm);
    r.number("a2Mm", w.a2Mm);
    r.number("theta3MinDeg", w.theta3MinRad, true);
    r.number("theta3MaxDeg", w.theta3MaxRad, true);
    r.number("theta4MinDeg", w.theta4MinRad, true);
    r.number("theta4MaxDeg", w.theta4MaxRad, true);
    r.rejectUnknown();
}

// "[json.exception.parse_error.101] parse error at line 3, column 5: syntax error ..." → line, column, text.
ProfileError syntaxError(const nlohmann::json::parse_error& e, const std::string& text, const std::string& source) {
    static const std::regex re(R"(line (\d+), column (\d+): (.*))");
    std::cmatch m;
    const char* what = e.what();
    if (std::regex_search(what, m, re))
        return {source + ":" + m[1].str() + ":" + m[2].str(), "invalid JSON: " + m[3].str(), ""};
    // Fall back to counting lines up to the byte offset the parser reports (1-based).
    size_t line = 1, column = 0;
    for (size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
        if (text[i] == '\n') {
            ++line;
            column = 0;
        } else {
            ++column;
        }
    }
    return {source + ":" + std::to_string(line) + ":" + std::to_string(column + 1),
            std::string("invalid JSON: ") + what, ""};
}

} // namespace

ProfileLoad loadProfileFromJson(const std::string& text, const std::string& sourceName) {
    ProfileLoad out;
    Json root;
    try {
        root = Json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
        out.errors.push_back(syntaxError(e, text, sourceName));
        return out;
    }
    if (!root.is_object()) {
        out.errors.push_back({sourceName, "the profile must be a JSON object, got " + typeName(root), ""});
        return out;
    }
    {
        const auto it = root.find("schemaVersion");
        if (it == root.end()) {
            out.errors.push_back({sourceName, "missing field 'schemaVersion'", "schemaVersion"});
            return out;
        }
        if (!it->is_number_integer() || it->get<long long>() != RobotProfile::kSchemaVersion) {
            out.errors.push_back({sourceName,
                                  "schemaVersion " + it->dump() + " is not supported (this build reads version " +
                                      std::to_string(RobotProfile::kSchemaVersion) + ")",
                                  "schemaVersion"});
            return out;
        }
    }
    RobotProfile p;
    p.wrist.reset();
    ObjectReader r(root, sourceName, out.errors);
    int version = 0;
    r.integer("schemaVersion", version);
    r.string("name", p.name);
    r.number("minZMm", p.minZMm);
    r.number("singularityMarginDeg", p.singularityMarginRad, true);
    if (const Json* cols = r.object("columns")) {
        ObjectReader cr(*cols, sourceName + ": columns", out.errors, "column");
        for (int i = 0; i < kColumnCount; ++i) {
            if (const Json* c = cr.object(kColumnNames[i]))
                readColumn(*c, sourceName + ": column " + kColumnNames[i], p.columns[i], out.errors);
        }
        cr.rejectUnknown();
    }
    if (const Json* w = r.object("wrist", true)) {
        p.wrist.emplace();
        readWrist(*w, sourceName + ": wrist", *p.wrist, out.errors);
    }
    r.rejectUnknown();
    if (!out.errors.empty())
        return out;
    for (ProfileError e : validate(p)) {
        e.where = sourceName + ": " + e.where;
        out.errors.push_back(std::move(e));
    }
    if (out.errors.empty())
        out.profile = std::move(p);
    return out;
}

ProfileLoad loadProfileFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        ProfileLoad out;
        out.errors.push_back({path, std::string("cannot open the profile: ") + std::strerror(errno), ""});
        return out;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    return loadProfileFromJson(ss.str(), path);
}

std::string profileToJson(const RobotProfile& p) {
    OrderedJson root;
    root["schemaVersion"] = RobotProfile::kSchemaVersion;
    root["name"] = p.name;
    root["minZMm"] = p.minZMm;
    root["singularityMarginDeg"] = radToDegForJson(p.singularityMarginRad);
    OrderedJson cols = OrderedJson::object();
    for (int i = 0; i < kColumnCount; ++i) {
        const ColumnProfile& c = p.columns[i];
        OrderedJson j;
        j["axisXMm"] = c.axisXMm;
        j["axisYMm"] = c.axisYMm;
        j["heightMm"] = c.heightMm;
        j["linkMm"] = c.linkMm;
        j["effectorOffsetXMm"] = c.effectorOffsetXMm;
        j["effectorOffsetYMm"] = c.effectorOffsetYMm;
        j["minDropMm"] = c.minDropMm;
        j["maxDropMm"] = c.maxDropMm;
        j["countsPerMm"] = c.countsPerMm;
        j["direction"] = c.direction;
        j["minTiltDeg"] = radToDegForJson(c.minTiltRad);
        j["maxTiltDeg"] = radToDegForJson(c.maxTiltRad);
        cols[kColumnNames[i]] = std::move(j);
    }
    root["columns"] = std::move(cols);
    if (p.wrist) {
        const WristProfile& w = *p.wrist;
        OrderedJson j;
        j["a1Mm"] = w.a1Mm;
        j["a2Mm"] = w.a2Mm;
        j["theta3MinDeg"] = radToDegForJson(w.theta3MinRad);
        j["theta3MaxDeg"] = radToDegForJson(w.theta3MaxRad);
        j["theta4MinDeg"] = radToDegForJson(w.theta4MinRad);
        j["theta4MaxDeg"] = radToDegForJson(w.theta4MaxRad);
        root["wrist"] = std::move(j);
    } else {
        root["wrist"] = nullptr;
    }
    return root.dump(2) + "\n";
}

std::string saveProfileFile(const RobotProfile& profile, const std::string& path) {
    const std::vector<ProfileError> errors = validate(profile);
    if (!errors.empty())
        return "not saved, the profile is invalid:\n" + formatErrors(errors);
    return saveFileAtomically(path, profileToJson(profile));
}

} // namespace delta
