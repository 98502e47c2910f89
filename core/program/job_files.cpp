// Sketch and pick-and-place documents as versioned JSON: strict loading with paths in every error, atomic saving.
#include "core/base/atomic_file.h"
#include "core/base/json_reader.h"
#include "core/program/generator.h"
#include "core/program/sketch.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

namespace delta {

using jsonread::Reader;
using nlohmann::json;

namespace {

constexpr const char* kSketchFormat = "deltastudio-sketch";
constexpr const char* kPickPlaceFormat = "deltastudio-pick-place";
constexpr double kDeg = std::numbers::pi / 180.0;

json vec(const Eigen::Vector2d& v) {
    return json::array({v.x(), v.y()});
}
json vec(const Eigen::Vector3d& v) {
    return json::array({v.x(), v.y(), v.z()});
}

bool readFile(const std::string& path, std::string& text) {
    std::ifstream in(path, std::ios::binary);
    if (!in)
        return false;
    std::ostringstream os;
    os << in.rdbuf();
    text = os.str();
    return true;
}

// The file's text read by `fromJson`, or the error "<path>: cannot open".
template <class Load> Load loadFile(const std::string& path, Load (*fromJson)(const std::string&, const std::string&)) {
    std::string text;
    if (!readFile(path, text)) {
        Load out;
        out.errors.push_back({path, 0, 0, "", "cannot open"});
        return out;
    }
    return fromJson(text, path);
}

void positive(Reader& r, const std::string& path, double v) {
    if (!(v > 0) || !std::isfinite(v))
        r.error(path, "must be positive");
}
void finite(Reader& r, const std::string& path, double v) {
    if (!std::isfinite(v))
        r.error(path, "must be finite");
}

void readDrawing(Reader& r, const json& d, DrawingOptions& o) {
    const std::string path = "drawing";
    if (!d.is_object()) {
        r.error(path, "must be an object");
        return;
    }
    r.keys(d, path,
           {"penDownZMm", "penUpZMm", "drawFeedMmPerS", "travelFeedMmPerS", "penFeedMmPerS", "toleranceMm",
            "joinToleranceMm", "optimiseTravel", "homeFirst"});
    r.number(d, "penDownZMm", path, o.penDownZMm, false);
    r.number(d, "penUpZMm", path, o.penUpZMm, false);
    if (r.number(d, "drawFeedMmPerS", path, o.drawFeedMmPerS, false))
        positive(r, "drawing.drawFeedMmPerS", o.drawFeedMmPerS);
    if (r.number(d, "travelFeedMmPerS", path, o.travelFeedMmPerS, false))
        positive(r, "drawing.travelFeedMmPerS", o.travelFeedMmPerS);
    if (r.number(d, "penFeedMmPerS", path, o.penFeedMmPerS, false))
        positive(r, "drawing.penFeedMmPerS", o.penFeedMmPerS);
    if (r.number(d, "toleranceMm", path, o.toleranceMm, false))
        positive(r, "drawing.toleranceMm", o.toleranceMm);
    r.number(d, "joinToleranceMm", path, o.joinToleranceMm, false);
    r.boolean(d, "optimiseTravel", path, o.optimiseTravel);
    r.boolean(d, "homeFirst", path, o.homeFirst);
    if (!(o.penUpZMm > o.penDownZMm))
        r.error("drawing.penUpZMm", "must be above penDownZMm");
}

std::optional<SketchShape> readShape(Reader& r, const json& s, const std::string& path) {
    if (!s.is_object()) {
        r.error(path, "must be an object");
        return std::nullopt;
    }
    std::string type;
    if (!r.string(s, "type", path, type, true))
        return std::nullopt;
    if (type == "polyline") {
        r.keys(s, path, {"type", "pointsMm", "closed"});
        SketchPolyline p;
        r.boolean(s, "closed", path, p.closed);
        const auto it = s.find("pointsMm");
        if (it == s.end() || !it->is_array()) {
            r.error(Reader::join(path, "pointsMm"), "must be an array of [x, y] points");
            return std::nullopt;
        }
        bool good = true;
        for (std::size_t i = 0; i < it->size(); ++i) {
            Eigen::Vector2d q;
            if (r.vector<2>((*it)[i], Reader::join(path, "pointsMm") + "[" + std::to_string(i) + "]", q))
                p.points.push_back(q);
            else
                good = false;
        }
        if (good && p.points.size() < 2)
            r.error(Reader::join(path, "pointsMm"), "needs at least 2 points");
        return p;
    }
    if (type == "line") {
        r.keys(s, path, {"type", "fromMm", "toMm"});
        SketchLine l;
        r.vector<2>(s, "fromMm", path, l.from);
        r.vector<2>(s, "toMm", path, l.to);
        return l;
    }
    if (type == "rect") {
        r.keys(s, path, {"type", "cornerMm", "widthMm", "heightMm"});
        SketchRect q;
        r.vector<2>(s, "cornerMm", path, q.corner);
        if (r.number(s, "widthMm", path, q.widthMm, true))
            positive(r, Reader::join(path, "widthMm"), q.widthMm);
        if (r.number(s, "heightMm", path, q.heightMm, true))
            positive(r, Reader::join(path, "heightMm"), q.heightMm);
        return q;
    }
    if (type == "circle") {
        r.keys(s, path, {"type", "centreMm", "radiusMm"});
        SketchCircle c;
        r.vector<2>(s, "centreMm", path, c.centre);
        if (r.number(s, "radiusMm", path, c.radiusMm, true))
            positive(r, Reader::join(path, "radiusMm"), c.radiusMm);
        return c;
    }
    if (type == "arc") {
        r.keys(s, path, {"type", "centreMm", "radiusMm", "startDeg", "sweepDeg"});
        SketchArc a;
        double startDeg = 0, sweepDeg = 0;
        r.vector<2>(s, "centreMm", path, a.centre);
        if (r.number(s, "radiusMm", path, a.radiusMm, true))
            positive(r, Reader::join(path, "radiusMm"), a.radiusMm);
        if (r.number(s, "startDeg", path, startDeg, true))
            finite(r, Reader::join(path, "startDeg"), startDeg);
        if (r.number(s, "sweepDeg", path, sweepDeg, true) && (sweepDeg == 0 || std::abs(sweepDeg) > 360))
            r.error(Reader::join(path, "sweepDeg"), "must be non-zero and at most 360 in magnitude");
        a.startRad = startDeg * kDeg;
        a.sweepRad = sweepDeg * kDeg;
        return a;
    }
    r.error(Reader::join(path, "type"), "'" + type + "' is not one of polyline, line, rect, circle, arc");
    return std::nullopt;
}

struct ShapeWriter {
    json operator()(const SketchPolyline& p) const {
        json pts = json::array();
        for (const auto& q : p.points)
            pts.push_back(vec(q));
        return {{"type", "polyline"}, {"pointsMm", pts}, {"closed", p.closed}};
    }
    json operator()(const SketchLine& l) const {
        return {{"type", "line"}, {"fromMm", vec(l.from)}, {"toMm", vec(l.to)}};
    }
    json operator()(const SketchRect& r) const {
        return {{"type", "rect"}, {"cornerMm", vec(r.corner)}, {"widthMm", r.widthMm}, {"heightMm", r.heightMm}};
    }
    json operator()(const SketchCircle& c) const {
        return {{"type", "circle"}, {"centreMm", vec(c.centre)}, {"radiusMm", c.radiusMm}};
    }
    json operator()(const SketchArc& a) const {
        return {{"type", "arc"},
                {"centreMm", vec(a.centre)},
                {"radiusMm", a.radiusMm},
                {"startDeg", a.startRad / kDeg},
                {"sweepDeg", a.sweepRad / kDeg}};
    }
};

} // namespace

namespace {

std::optional<Sketch> readSketch(Reader& r, const std::string& text) {
    const json doc = r.document(text, kSketchFormat, Sketch::kFormatVersion);
    if (doc.is_null())
        return std::nullopt;
    r.keys(doc, "", {"format", "version", "name", "drawing", "shapes"});
    Sketch sketch;
    r.string(doc, "name", "", sketch.name, false);
    if (const auto d = doc.find("drawing"); d != doc.end())
        readDrawing(r, *d, sketch.drawing);
    const auto shapes = doc.find("shapes");
    if (shapes == doc.end() || !shapes->is_array()) {
        r.error("shapes", "must be an array");
        return std::nullopt;
    }
    for (std::size_t i = 0; i < shapes->size(); ++i)
        if (auto s = readShape(r, (*shapes)[i], Reader::index("shapes", i)))
            sketch.shapes.push_back(std::move(*s));
    if (!r.ok())
        return std::nullopt;
    return sketch;
}

} // namespace

SketchLoad sketchFromJson(const std::string& text, const std::string& sourceName) {
    Reader r(sourceName);
    SketchLoad out;
    out.sketch = readSketch(r, text);
    out.errors = r.errors();
    return out;
}

SketchLoad loadSketchFile(const std::string& path) {
    return loadFile<SketchLoad>(path, sketchFromJson);
}

std::string sketchToJson(const Sketch& sketch) {
    json shapes = json::array();
    for (const SketchShape& s : sketch.shapes)
        shapes.push_back(std::visit(ShapeWriter{}, s));
    const DrawingOptions& o = sketch.drawing;
    const json doc = {{"format", kSketchFormat},
                      {"version", Sketch::kFormatVersion},
                      {"name", sketch.name},
                      {"drawing",
                       {{"penDownZMm", o.penDownZMm},
                        {"penUpZMm", o.penUpZMm},
                        {"drawFeedMmPerS", o.drawFeedMmPerS},
                        {"travelFeedMmPerS", o.travelFeedMmPerS},
                        {"penFeedMmPerS", o.penFeedMmPerS},
                        {"toleranceMm", o.toleranceMm},
                        {"joinToleranceMm", o.joinToleranceMm},
                        {"optimiseTravel", o.optimiseTravel},
                        {"homeFirst", o.homeFirst}}},
                      {"shapes", shapes}};
    return doc.dump(2) + "\n";
}

std::string saveSketchFile(const Sketch& sketch, const std::string& path) {
    return saveFileAtomically(path, sketchToJson(sketch));
}

namespace {

std::optional<PickPlaceJob> readPickPlace(Reader& r, const std::string& text) {
    const json doc = r.document(text, kPickPlaceFormat, PickPlaceJob::kFormatVersion);
    if (doc.is_null())
        return std::nullopt;
    r.keys(doc, "", {"format", "version", "name", "options", "items"});
    PickPlaceJob job;
    r.string(doc, "name", "", job.name, false);
    if (const auto it = doc.find("options"); it != doc.end()) {
        const json& o = *it;
        if (!o.is_object()) {
            r.error("options", "must be an object");
        } else {
            PickPlaceOptions& p = job.options;
            r.keys(o, "options",
                   {"approachHeightMm", "gripAngleDeg", "releaseAngleDeg", "servo", "dwellS", "travelFeedMmPerS",
                    "approachFeedMmPerS", "homeFirst"});
            if (r.number(o, "approachHeightMm", "options", p.approachHeightMm, false))
                positive(r, "options.approachHeightMm", p.approachHeightMm);
            for (auto [key, value] :
                 {std::pair{"gripAngleDeg", &p.gripAngleDeg}, {"releaseAngleDeg", &p.releaseAngleDeg}})
                if (r.number(o, key, "options", *value, false) && !(*value >= 0 && *value <= 180))
                    r.error(std::string("options.") + key, "must lie in 0..180 degrees");
            double servo = p.servo;
            if (r.number(o, "servo", "options", servo, false)) {
                if (servo < 0 || servo > 255 || servo != std::floor(servo))
                    r.error("options.servo", "must be a whole number 0..255");
                else
                    p.servo = static_cast<int>(servo);
            }
            if (r.number(o, "dwellS", "options", p.dwellS, false) && !(p.dwellS >= 0))
                r.error("options.dwellS", "must not be negative");
            if (r.number(o, "travelFeedMmPerS", "options", p.travelFeedMmPerS, false))
                positive(r, "options.travelFeedMmPerS", p.travelFeedMmPerS);
            if (r.number(o, "approachFeedMmPerS", "options", p.approachFeedMmPerS, false))
                positive(r, "options.approachFeedMmPerS", p.approachFeedMmPerS);
            r.boolean(o, "homeFirst", "options", p.homeFirst);
        }
    }
    const auto items = doc.find("items");
    if (items == doc.end() || !items->is_array()) {
        r.error("items", "must be an array");
        return std::nullopt;
    }
    for (std::size_t i = 0; i < items->size(); ++i) {
        const std::string path = "items[" + std::to_string(i) + "]";
        const json& it = (*items)[i];
        if (!it.is_object()) {
            r.error(path, "must be an object");
            continue;
        }
        r.keys(it, path, {"label", "pickMm", "placeMm"});
        PickPlaceItem item;
        r.string(it, "label", path, item.label, false);
        r.vector<3>(it, "pickMm", path, item.pickMm);
        r.vector<3>(it, "placeMm", path, item.placeMm);
        job.items.push_back(item);
    }
    if (!r.ok())
        return std::nullopt;
    return job;
}

} // namespace

PickPlaceLoad pickPlaceFromJson(const std::string& text, const std::string& sourceName) {
    Reader r(sourceName);
    PickPlaceLoad out;
    out.job = readPickPlace(r, text);
    out.errors = r.errors();
    return out;
}

PickPlaceLoad loadPickPlaceFile(const std::string& path) {
    return loadFile<PickPlaceLoad>(path, pickPlaceFromJson);
}

std::string pickPlaceToJson(const PickPlaceJob& job) {
    const PickPlaceOptions& o = job.options;
    json items = json::array();
    for (const PickPlaceItem& i : job.items) {
        json j = {{"pickMm", vec(i.pickMm)}, {"placeMm", vec(i.placeMm)}};
        if (!i.label.empty())
            j["label"] = i.label;
        items.push_back(j);
    }
    const json doc = {{"format", kPickPlaceFormat},
                      {"version", PickPlaceJob::kFormatVersion},
                      {"name", job.name},
                      {"options",
                       {{"approachHeightMm", o.approachHeightMm},
                        {"gripAngleDeg", o.gripAngleDeg},
                        {"releaseAngleDeg", o.releaseAngleDeg},
                        {"servo", o.servo},
                        {"dwellS", o.dwellS},
                        {"travelFeedMmPerS", o.travelFeedMmPerS},
                        {"approachFeedMmPerS", o.approachFeedMmPerS},
                        {"homeFirst", o.homeFirst}}},
                      {"items", items}};
    return doc.dump(2) + "\n";
}

std::string savePickPlaceFile(const PickPlaceJob& job, const std::string& path) {
    return saveFileAtomically(path, pickPlaceToJson(job));
}

} // namespace delta
