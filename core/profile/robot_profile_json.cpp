// JSON load/save of a RobotProfile (schema version 1, units in the key names); every problem reported with its place.
#include "core/base/atomic_file.h"
#include "core/base/json_reader.h"
#include "core/profile/robot_profile.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace delta {

namespace {

using Json = nlohmann::json;
using jsonread::Reader;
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

void readColumn(Reader& r, const Json& obj, const std::string& path, ColumnProfile& c) {
    double minTiltDeg = 0, maxTiltDeg = 0;
    r.number(obj, "axisXMm", path, c.axisXMm, true);
    r.number(obj, "axisYMm", path, c.axisYMm, true);
    r.number(obj, "heightMm", path, c.heightMm, true);
    r.number(obj, "linkMm", path, c.linkMm, true);
    r.number(obj, "effectorOffsetXMm", path, c.effectorOffsetXMm, true);
    r.number(obj, "effectorOffsetYMm", path, c.effectorOffsetYMm, true);
    r.number(obj, "minDropMm", path, c.minDropMm, true);
    r.number(obj, "maxDropMm", path, c.maxDropMm, true);
    r.number(obj, "countsPerMm", path, c.countsPerMm, true);
    r.integer(obj, "direction", path, c.direction, true);
    if (r.number(obj, "minTiltDeg", path, minTiltDeg, true))
        c.minTiltRad = degToRad(minTiltDeg);
    if (r.number(obj, "maxTiltDeg", path, maxTiltDeg, true))
        c.maxTiltRad = degToRad(maxTiltDeg);
    r.keys(obj, path,
           {"axisXMm", "axisYMm", "heightMm", "linkMm", "effectorOffsetXMm", "effectorOffsetYMm", "minDropMm",
            "maxDropMm", "countsPerMm", "direction", "minTiltDeg", "maxTiltDeg"});
}

void readWrist(Reader& r, const Json& obj, WristProfile& w) {
    const std::string path = "wrist";
    r.number(obj, "a1Mm", path, w.a1Mm, true);
    r.number(obj, "a2Mm", path, w.a2Mm, true);
    for (auto [key, rad] : {std::pair{"theta3MinDeg", &w.theta3MinRad},
                            {"theta3MaxDeg", &w.theta3MaxRad},
                            {"theta4MinDeg", &w.theta4MinRad},
                            {"theta4MaxDeg", &w.theta4MaxRad}}) {
        double deg = 0;
        if (r.number(obj, key, path, deg, true))
            *rad = degToRad(deg);
    }
    r.keys(obj, path, {"a1Mm", "a2Mm", "theta3MinDeg", "theta3MaxDeg", "theta4MinDeg", "theta4MaxDeg"});
}

// The fields of a parsed profile (its schemaVersion already checked).
RobotProfile readProfile(Reader& r, const Json& root) {
    RobotProfile p;
    p.wrist.reset();
    int version = 0;
    r.integer(root, "schemaVersion", "", version, true);
    r.string(root, "name", "", p.name, true);
    r.number(root, "minZMm", "", p.minZMm, true);
    double marginDeg = 0;
    if (r.number(root, "singularityMarginDeg", "", marginDeg, true))
        p.singularityMarginRad = degToRad(marginDeg);
    if (const Json* cols = r.object(root, "columns", "")) {
        for (int i = 0; i < kColumnCount; ++i)
            if (const Json* c = r.object(*cols, kColumnNames[i], "columns"))
                readColumn(r, *c, Reader::join("columns", kColumnNames[i]), p.columns[i]);
        r.keys(*cols, "columns", {kColumnNames[0], kColumnNames[1], kColumnNames[2]});
    }
    if (const Json* w = r.object(root, "wrist", "", true)) {
        p.wrist.emplace();
        readWrist(r, *w, *p.wrist);
    }
    r.keys(root, "", {"schemaVersion", "name", "minZMm", "singularityMarginDeg", "columns", "wrist"});
    return p;
}

} // namespace

ProfileLoad loadProfileFromJson(const std::string& text, const std::string& sourceName) {
    ProfileLoad out;
    Reader r(sourceName);
    const Json root = r.parse(text);
    if (!r.ok()) {
        out.errors.push_back(r.errors().front());
        return out;
    }
    if (!root.is_object()) {
        out.errors.push_back(
            {sourceName, 0, 0, "", "the profile must be a JSON object, got " + Reader::typeName(root)});
        return out;
    }
    {
        const auto it = root.find("schemaVersion");
        if (it == root.end()) {
            out.errors.push_back({sourceName, 0, 0, "schemaVersion", "missing"});
            return out;
        }
        if (!it->is_number_integer() || it->get<long long>() != RobotProfile::kSchemaVersion) {
            out.errors.push_back({sourceName, 0, 0, "schemaVersion",
                                  it->dump() + " is not supported (this build reads version " +
                                      std::to_string(RobotProfile::kSchemaVersion) + ")"});
            return out;
        }
    }
    RobotProfile p = readProfile(r, root);
    out.errors = r.errors();
    if (!out.errors.empty())
        return out;
    for (Error e : validate(p)) {
        e.file = sourceName;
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
        out.errors.push_back({path, 0, 0, "", std::string("cannot open the profile: ") + std::strerror(errno)});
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
    const std::vector<Error> errors = validate(profile);
    if (!errors.empty())
        return "not saved, the profile is invalid:\n" + formatErrors(errors);
    return saveFileAtomically(path, profileToJson(profile));
}

} // namespace delta
