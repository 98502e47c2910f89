// SVG import: a minimal XML element reader, SVG transforms, path data (M L H V C S Q T A Z), curve flattening.
#include "core/program/svg_import.h"

#include "core/base/number_format.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

namespace delta {

namespace {

using Affine = Eigen::Matrix3d;
using V2 = Eigen::Vector2d;

V2 apply(const Affine& m, const V2& p) {
    return (m * Eigen::Vector3d(p.x(), p.y(), 1)).head<2>();
}

// Largest stretch of the linear part: distances in user units grow by at most this factor.
double maxScale(const Affine& m) {
    const double a = m(0, 0), b = m(0, 1), c = m(1, 0), d = m(1, 1);
    const double f = a * a + b * b + c * c + d * d;
    const double det = a * d - b * c;
    return std::sqrt(std::max(0.0, (f + std::sqrt(std::max(0.0, f * f - 4 * det * det))) / 2));
}

Affine translate(double x, double y) {
    Affine m = Affine::Identity();
    m(0, 2) = x;
    m(1, 2) = y;
    return m;
}
Affine scale(double x, double y) {
    Affine m = Affine::Identity();
    m(0, 0) = x;
    m(1, 1) = y;
    return m;
}
Affine rotateDeg(double a) {
    const double r = a * std::numbers::pi / 180;
    Affine m = Affine::Identity();
    m(0, 0) = std::cos(r);
    m(0, 1) = -std::sin(r);
    m(1, 0) = std::sin(r);
    m(1, 1) = std::cos(r);
    return m;
}

// Reads SVG numbers ("-1.5e3", ".5", "1.5.5" = 1.5 then .5) and separators from a string.
class Scanner {
public:
    explicit Scanner(std::string_view s) : s_(s) {}
    void skip() {
        while (i_ < s_.size() && (std::isspace(static_cast<unsigned char>(s_[i_])) || s_[i_] == ','))
            ++i_;
    }
    void skipSpace() {
        while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_])))
            ++i_;
    }
    bool done() {
        skip();
        return i_ >= s_.size();
    }
    char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
    void advance() { ++i_; }
    std::size_t pos() const { return i_; }
    std::string_view rest() const { return s_.substr(std::min(i_, s_.size()), 12); }

    bool number(double& out) {
        skip();
        std::size_t j = i_;
        if (j < s_.size() && (s_[j] == '+' || s_[j] == '-'))
            ++j;
        bool digits = false;
        while (j < s_.size() && std::isdigit(static_cast<unsigned char>(s_[j]))) {
            ++j;
            digits = true;
        }
        if (j < s_.size() && s_[j] == '.') {
            ++j;
            while (j < s_.size() && std::isdigit(static_cast<unsigned char>(s_[j]))) {
                ++j;
                digits = true;
            }
        }
        if (!digits)
            return false;
        if (j < s_.size() && (s_[j] == 'e' || s_[j] == 'E')) {
            std::size_t k = j + 1;
            if (k < s_.size() && (s_[k] == '+' || s_[k] == '-'))
                ++k;
            if (k < s_.size() && std::isdigit(static_cast<unsigned char>(s_[k]))) {
                while (k < s_.size() && std::isdigit(static_cast<unsigned char>(s_[k])))
                    ++k;
                j = k;
            }
        }
        const char* b = s_.data() + (s_[i_] == '+' ? i_ + 1 : i_);
        const auto res = std::from_chars(b, s_.data() + j, out);
        if (res.ec != std::errc() || !std::isfinite(out))
            return false;
        i_ = j;
        return true;
    }
    // An arc flag: a single '0' or '1' (may be written without separators: "a1 1 0 00 5 5").
    bool flag(bool& out) {
        skip();
        if (i_ < s_.size() && (s_[i_] == '0' || s_[i_] == '1')) {
            out = s_[i_] == '1';
            ++i_;
            return true;
        }
        return false;
    }
    // An identifier such as a transform name.
    std::string_view word() {
        skip();
        const std::size_t b = i_;
        while (i_ < s_.size() && (std::isalpha(static_cast<unsigned char>(s_[i_]))))
            ++i_;
        return s_.substr(b, i_ - b);
    }

private:
    std::string_view s_;
    std::size_t i_ = 0;
};

struct XmlElement {
    std::string name;
    std::map<std::string, std::string> attrs;
    std::size_t line = 0;
    const std::string* attr(const char* key) const {
        const auto it = attrs.find(key);
        return it == attrs.end() ? nullptr : &it->second;
    }
};

std::string decodeEntities(std::string_view v) {
    std::string out;
    out.reserve(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
        if (v[i] != '&') {
            out += v[i];
            continue;
        }
        const std::size_t semi = v.find(';', i);
        if (semi == std::string_view::npos) {
            out += v[i];
            continue;
        }
        const std::string_view e = v.substr(i + 1, semi - i - 1);
        if (e == "amp")
            out += '&';
        else if (e == "lt")
            out += '<';
        else if (e == "gt")
            out += '>';
        else if (e == "quot")
            out += '"';
        else if (e == "apos")
            out += '\'';
        else if (!e.empty() && e[0] == '#') {
            unsigned code = 0;
            const bool hex = e.size() > 1 && (e[1] == 'x' || e[1] == 'X');
            std::from_chars(e.data() + (hex ? 2 : 1), e.data() + e.size(), code, hex ? 16 : 10);
            out += code < 128 ? static_cast<char>(code) : '?';
        } else {
            out += '&';
            continue;
        }
        i = semi;
    }
    return out;
}

struct PathCursor;
struct XmlCursor;

class Importer {
public:
    Importer(const SvgImportOptions& o, std::string source, SvgImport& out)
        : opt_(o), source_(std::move(source)), out_(out) {}

    void run(std::string_view text);
    Sketch result() const;

private:
    void error(std::size_t line, const std::string& what) {
        out_.errors.push_back({source_, static_cast<int>(line), 0, "", what});
    }
    void warn(const std::string& what) {
        if (warned_.insert(what).second)
            out_.warnings.push_back(source_ + ": " + what);
    }
    void start(const XmlElement& e, bool selfClosing);
    void end(const std::string& name, std::size_t line);
    bool parseTransform(const XmlElement& e, Affine& m);
    bool length(const XmlElement& e, const char* key, double& v, bool required, double fallback = 0);
    void shape(const XmlElement& e, const Affine& m);
    void path(const XmlElement& e, const Affine& m);
    bool pathSegment(PathCursor& p, const Affine& m);
    bool skipMarkup(XmlCursor& c, bool& stop);
    bool tag(XmlCursor& c);
    bool attribute(XmlCursor& c, std::size_t& j, XmlElement& e, bool closing);
    void points(const XmlElement& e, const Affine& m, bool closed);
    void ellipse(const V2& c, double rx, double ry, const Affine& m);
    void emit(std::vector<V2>& pts, bool closed, const Affine& m);
    void rootViewport(const XmlElement& e);

    const SvgImportOptions& opt_;
    std::string source_;
    SvgImport& out_;
    std::vector<std::pair<std::string, Affine>> stack_;
    int skipDepth_ = 0;
    bool sawRoot_ = false;
    Affine base_ = Affine::Identity();
    std::vector<SketchPolyline> lines_;
    std::set<std::string> warned_;
};

// Physical size of an SVG length (width="210mm") in millimetres; false if not absolute.
bool absoluteLengthMm(std::string_view v, double& mm) {
    Scanner s(v);
    double x;
    if (!s.number(x))
        return false;
    const std::string_view unit = v.substr(s.pos());
    static const std::pair<std::string_view, double> units[] = {{"mm", 1.0},       {"cm", 10.0},     {"in", 25.4},
                                                                {"pt", 25.4 / 72}, {"pc", 25.4 / 6}, {"px", 25.4 / 96},
                                                                {"", 25.4 / 96}};
    for (const auto& [name, factor] : units)
        if (unit == name) {
            mm = x * factor;
            return true;
        }
    return false;
}

void Importer::rootViewport(const XmlElement& e) {
    double w = 0, h = 0;
    const bool hasW = e.attr("width") && absoluteLengthMm(*e.attr("width"), w);
    const bool hasH = e.attr("height") && absoluteLengthMm(*e.attr("height"), h);
    double vb[4];
    bool hasViewBox = false;
    if (const std::string* v = e.attr("viewBox")) {
        Scanner s(*v);
        hasViewBox = s.number(vb[0]) && s.number(vb[1]) && s.number(vb[2]) && s.number(vb[3]) && s.done() &&
                     vb[2] > 0 && vb[3] > 0;
        if (!hasViewBox)
            error(e.line, "<svg> viewBox: expected four numbers, width and height positive");
    }
    if (opt_.mmPerUnit) {
        base_ = scale(*opt_.mmPerUnit, *opt_.mmPerUnit);
        return;
    }
    const double px = 25.4 / 96;
    if (hasViewBox) {
        // preserveAspectRatio's default, xMidYMid meet: one scale, the viewBox centred.
        const double sx = hasW ? w / vb[2] : (hasH ? h / vb[3] : px);
        const double sy = hasH ? h / vb[3] : sx;
        const double s = std::min(sx, hasW ? sy : sx);
        const double width = hasW ? w : vb[2] * s, height = hasH ? h : vb[3] * s;
        base_ = translate((width - vb[2] * s) / 2 - vb[0] * s, (height - vb[3] * s) / 2 - vb[1] * s) * scale(s, s);
    } else {
        base_ = scale(px, px);
    }
}

bool Importer::parseTransform(const XmlElement& e, Affine& m) {
    const std::string* t = e.attr("transform");
    if (!t)
        return true;
    Scanner s(*t);
    while (!s.done()) {
        const std::string_view name = s.word();
        s.skipSpace();
        if (name.empty() || s.peek() != '(') {
            error(e.line,
                  "<" + e.name + "> transform: expected a transform name and '(' at '" + std::string(s.rest()) + "'");
            return false;
        }
        s.advance();
        double a[6];
        int n = 0;
        while (n < 6 && s.number(a[n]))
            ++n;
        s.skip();
        if (s.peek() != ')') {
            error(e.line, "<" + e.name + "> transform: expected ')' at '" + std::string(s.rest()) + "'");
            return false;
        }
        s.advance();
        Affine t2 = Affine::Identity();
        if (name == "translate" && (n == 1 || n == 2))
            t2 = translate(a[0], n == 2 ? a[1] : 0);
        else if (name == "scale" && (n == 1 || n == 2))
            t2 = scale(a[0], n == 2 ? a[1] : a[0]);
        else if (name == "rotate" && n == 1)
            t2 = rotateDeg(a[0]);
        else if (name == "rotate" && n == 3)
            t2 = translate(a[1], a[2]) * rotateDeg(a[0]) * translate(-a[1], -a[2]);
        else if (name == "matrix" && n == 6) {
            t2 << a[0], a[2], a[4], a[1], a[3], a[5], 0, 0, 1;
        } else if (name == "skewX" && n == 1)
            t2(0, 1) = std::tan(a[0] * std::numbers::pi / 180);
        else if (name == "skewY" && n == 1)
            t2(1, 0) = std::tan(a[0] * std::numbers::pi / 180);
        else {
            error(e.line, "<" + e.name + "> transform: " + std::string(name) + " with " + std::to_string(n) +
                              " numbers is not a transform");
            return false;
        }
        m = m * t2;
    }
    return true;
}

bool Importer::length(const XmlElement& e, const char* key, double& v, bool required, double fallback) {
    const std::string* s = e.attr(key);
    if (!s) {
        if (required)
            error(e.line, "<" + e.name + "> " + key + ": missing");
        v = fallback;
        return !required;
    }
    Scanner sc(*s);
    if (!sc.number(v)) {
        error(e.line, "<" + e.name + "> " + key + ": '" + *s + "' is not a number");
        return false;
    }
    sc.skipSpace();
    const std::string_view unit = std::string_view(*s).substr(sc.pos());
    if (!unit.empty() && unit != "px") {
        error(e.line,
              "<" + e.name + "> " + key + ": unit '" + std::string(unit) + "' is not supported here (use user units)");
        return false;
    }
    return true;
}

void Importer::emit(std::vector<V2>& pts, bool closed, const Affine& m) {
    if (pts.size() < 2) {
        pts.clear();
        return;
    }
    SketchPolyline p;
    p.closed = closed;
    for (const V2& q : pts) {
        const V2 r = apply(m, q);
        if (p.points.empty() || (r - p.points.back()).norm() > 1e-12)
            p.points.push_back(r);
    }
    if (closed && p.points.size() > 2 && (p.points.front() - p.points.back()).norm() <= 1e-9)
        p.points.pop_back();
    if (p.points.size() >= 2)
        lines_.push_back(std::move(p));
    pts.clear();
}

void Importer::ellipse(const V2& c, double rx, double ry, const Affine& m) {
    const double tol = opt_.toleranceMm / std::max(maxScale(m), 1e-12);
    const int n = std::max(8, arcSegments(std::max(rx, ry), 2 * std::numbers::pi, tol));
    std::vector<V2> pts;
    for (int k = 0; k < n; ++k) {
        const double a = 2 * std::numbers::pi * k / n;
        pts.emplace_back(c.x() + rx * std::cos(a), c.y() + ry * std::sin(a));
    }
    emit(pts, true, m);
}

void Importer::points(const XmlElement& e, const Affine& m, bool closed) {
    const std::string* v = e.attr("points");
    if (!v) {
        error(e.line, "<" + e.name + "> points: missing");
        return;
    }
    Scanner s(*v);
    std::vector<V2> pts;
    while (!s.done()) {
        double x, y;
        if (!s.number(x) || !s.number(y)) {
            error(e.line, "<" + e.name + "> points: expected a pair of numbers at '" + std::string(s.rest()) +
                              "' (character " + std::to_string(s.pos() + 1) + ")");
            return;
        }
        pts.emplace_back(x, y);
    }
    emit(pts, closed, m);
}

void flattenCubic(const V2& p0, const V2& p1, const V2& p2, const V2& p3, double tol, std::vector<V2>& out, int depth) {
    // The curve lies in the hull of its control points: when both inner points are within `tol`
    // of the chord, so is the curve.
    const V2 chord = p3 - p0;
    const double len = chord.norm();
    auto dist = [&](const V2& q) {
        if (len < 1e-12)
            return (q - p0).norm();
        return std::abs(chord.x() * (q.y() - p0.y()) - chord.y() * (q.x() - p0.x())) / len;
    };
    if (depth >= 18 || std::max(dist(p1), dist(p2)) <= tol) {
        out.push_back(p3);
        return;
    }
    const V2 a = (p0 + p1) / 2, b = (p1 + p2) / 2, c = (p2 + p3) / 2;
    const V2 ab = (a + b) / 2, bc = (b + c) / 2, mid = (ab + bc) / 2;
    flattenCubic(p0, a, ab, mid, tol, out, depth + 1);
    flattenCubic(mid, bc, c, p3, tol, out, depth + 1);
}

// Elliptical arc from its endpoint form to centre form, SVG 1.1 implementation notes F.6.5/F.6.6.
void flattenArc(const V2& p1, double rx, double ry, double phiDeg, bool large, bool sweep, const V2& p2, double tol,
                std::vector<V2>& out) {
    if ((p1 - p2).norm() < 1e-12)
        return;
    rx = std::abs(rx);
    ry = std::abs(ry);
    if (rx < 1e-12 || ry < 1e-12) {
        out.push_back(p2);
        return;
    }
    const double phi = phiDeg * std::numbers::pi / 180;
    const double cp = std::cos(phi), sp = std::sin(phi);
    const V2 h = (p1 - p2) / 2;
    const double x1 = cp * h.x() + sp * h.y(), y1 = -sp * h.x() + cp * h.y();
    const double lambda = x1 * x1 / (rx * rx) + y1 * y1 / (ry * ry);
    if (lambda > 1) {
        rx *= std::sqrt(lambda);
        ry *= std::sqrt(lambda);
    }
    const double num = rx * rx * ry * ry - rx * rx * y1 * y1 - ry * ry * x1 * x1;
    const double den = rx * rx * y1 * y1 + ry * ry * x1 * x1;
    double coef = den > 0 ? std::sqrt(std::max(0.0, num / den)) : 0;
    if (large == sweep)
        coef = -coef;
    const double cx1 = coef * rx * y1 / ry, cy1 = -coef * ry * x1 / rx;
    const V2 mid = (p1 + p2) / 2;
    const V2 c(cp * cx1 - sp * cy1 + mid.x(), sp * cx1 + cp * cy1 + mid.y());
    auto angle = [](double ux, double uy, double vx, double vy) {
        return std::atan2(ux * vy - uy * vx, ux * vx + uy * vy);
    };
    const double theta1 = angle(1, 0, (x1 - cx1) / rx, (y1 - cy1) / ry);
    double dTheta = angle((x1 - cx1) / rx, (y1 - cy1) / ry, (-x1 - cx1) / rx, (-y1 - cy1) / ry);
    if (!sweep && dTheta > 0)
        dTheta -= 2 * std::numbers::pi;
    else if (sweep && dTheta < 0)
        dTheta += 2 * std::numbers::pi;
    const int n = arcSegments(std::max(rx, ry), dTheta, tol);
    for (int k = 1; k < n; ++k) {
        const double t = theta1 + dTheta * k / n;
        out.emplace_back(c.x() + rx * cp * std::cos(t) - ry * sp * std::sin(t),
                         c.y() + rx * sp * std::cos(t) + ry * cp * std::sin(t));
    }
    out.push_back(p2);
}

// One <path>'s d while it is read: the scanner, the points of the open subpath and the modal state.
struct PathCursor {
    PathCursor(std::string_view d, double tolerance) : s(d), tol(tolerance) {}
    Scanner s;
    double tol;
    std::vector<V2> pts;
    V2 cur{0, 0}, start{0, 0}, lastCtrl{0, 0};
    char prev = 0, cmd = 0;
    double a[7] = {};
    std::string problem; // why reading stopped

    bool fail(const std::string& what) {
        problem = what + " at '" + std::string(s.rest()) + "' (character " + std::to_string(s.pos() + 1) + ")";
        return false;
    }
    char up() const { return static_cast<char>(std::toupper(static_cast<unsigned char>(cmd))); }
    bool relative() const { return std::islower(static_cast<unsigned char>(cmd)); }
    V2 base() const { return relative() ? cur : V2(0, 0); }
    bool read(int n) {
        for (int i = 0; i < n; ++i)
            if (!s.number(a[i]))
                return fail(std::string("expected a number for ") + cmd);
        return true;
    }
    // The command letter, or the previous one repeated before more numbers.
    bool command() {
        const char c = s.peek();
        if (std::isalpha(static_cast<unsigned char>(c))) {
            if (!std::strchr("MLHVCSQTAZmlhvcsqtaz", c))
                return fail(std::string("unknown command '") + c + "'");
            cmd = c;
            s.advance();
        } else if (cmd == 0) {
            return fail("expected a command (M)");
        } else if (cmd == 'Z' || cmd == 'z') {
            return fail("expected a command after Z");
        }
        if (prev == 0 && up() != 'M')
            return fail("a path must start with M");
        return true;
    }
    // The control point reflected from the previous curve when it was of the same kind.
    V2 reflected(const char* kinds) const {
        const char pu = static_cast<char>(std::toupper(static_cast<unsigned char>(prev)));
        return (pu == kinds[0] || pu == kinds[1]) ? V2(2 * cur - lastCtrl) : cur;
    }
    bool cubic() { // C and S
        const V2 b = base();
        V2 c1, c2, p;
        if (up() == 'C') {
            if (!read(6))
                return false;
            c1 = b + V2(a[0], a[1]);
            c2 = b + V2(a[2], a[3]);
            p = b + V2(a[4], a[5]);
        } else {
            if (!read(4))
                return false;
            c1 = reflected("CS");
            c2 = b + V2(a[0], a[1]);
            p = b + V2(a[2], a[3]);
        }
        flattenCubic(cur, c1, c2, p, tol, pts, 0);
        lastCtrl = c2;
        cur = p;
        return true;
    }
    bool quadratic() { // Q and T
        const V2 b = base();
        V2 q, p;
        if (up() == 'Q') {
            if (!read(4))
                return false;
            q = b + V2(a[0], a[1]);
            p = b + V2(a[2], a[3]);
        } else {
            if (!read(2))
                return false;
            q = reflected("QT");
            p = b + V2(a[0], a[1]);
        }
        // A quadratic is the cubic with control points 2/3 of the way to its one control point.
        flattenCubic(cur, cur + 2.0 / 3 * (q - cur), p + 2.0 / 3 * (q - p), p, tol, pts, 0);
        lastCtrl = q;
        cur = p;
        return true;
    }
    bool arc() {
        bool large = false, sweep = false;
        if (!s.number(a[0]) || !s.number(a[1]) || !s.number(a[2]))
            return fail("expected a number for " + std::string(1, cmd));
        if (!s.flag(large) || !s.flag(sweep))
            return fail("expected an arc flag (0 or 1)");
        if (!s.number(a[3]) || !s.number(a[4]))
            return fail("expected a number for " + std::string(1, cmd));
        const V2 p = base() + V2(a[3], a[4]);
        flattenArc(cur, a[0], a[1], a[2], large, sweep, p, tol, pts);
        cur = p;
        return true;
    }
};

void Importer::path(const XmlElement& e, const Affine& m) {
    const std::string* d = e.attr("d");
    if (!d) {
        error(e.line, "<path> d: missing");
        return;
    }
    PathCursor p(*d, opt_.toleranceMm / std::max(maxScale(m), 1e-12));
    while (!p.s.done()) {
        if (!p.command()) {
            error(e.line, "<path> d: " + p.problem);
            return;
        }
        const char up = p.up();
        if (!pathSegment(p, m)) {
            error(e.line, "<path> d: " + p.problem);
            return;
        }
        p.prev = up == 'M' ? 'M' : p.cmd;
    }
    emit(p.pts, false, m);
}

// One command's numbers after its letter; subpaths end on M and Z.
bool Importer::pathSegment(PathCursor& p, const Affine& m) {
    const bool rel = p.relative();
    const V2 base = p.base();
    switch (p.up()) {
    case 'M':
        if (!p.read(2))
            return false;
        emit(p.pts, false, m);
        p.cur = base + V2(p.a[0], p.a[1]);
        p.start = p.cur;
        p.pts.push_back(p.cur);
        p.cmd = rel ? 'l' : 'L'; // further pairs are line-tos
        return true;
    case 'L':
        if (!p.read(2))
            return false;
        p.cur = base + V2(p.a[0], p.a[1]);
        p.pts.push_back(p.cur);
        return true;
    case 'H':
        if (!p.read(1))
            return false;
        p.cur.x() = (rel ? p.cur.x() : 0) + p.a[0];
        p.pts.push_back(p.cur);
        return true;
    case 'V':
        if (!p.read(1))
            return false;
        p.cur.y() = (rel ? p.cur.y() : 0) + p.a[0];
        p.pts.push_back(p.cur);
        return true;
    case 'C':
    case 'S':
        return p.cubic();
    case 'Q':
    case 'T':
        return p.quadratic();
    case 'A':
        return p.arc();
    case 'Z':
        if (!p.pts.empty())
            p.pts.push_back(p.start);
        emit(p.pts, true, m);
        p.cur = p.start;
        p.pts.push_back(p.cur); // a following command continues from the subpath's start
        return true;
    default:
        return p.fail(std::string("unknown command '") + p.cmd + "'");
    }
}

void Importer::shape(const XmlElement& e, const Affine& m) {
    if (e.name == "path") {
        path(e, m);
    } else if (e.name == "polyline" || e.name == "polygon") {
        points(e, m, e.name == "polygon");
    } else if (e.name == "line") {
        double x1, y1, x2, y2;
        bool ok = length(e, "x1", x1, false);
        ok &= length(e, "y1", y1, false);
        ok &= length(e, "x2", x2, false);
        ok &= length(e, "y2", y2, false);
        if (ok) {
            std::vector<V2> pts = {{x1, y1}, {x2, y2}};
            emit(pts, false, m);
        }
    } else if (e.name == "rect") {
        double x, y, w, h;
        bool ok = length(e, "x", x, false);
        ok &= length(e, "y", y, false);
        ok &= length(e, "width", w, true);
        ok &= length(e, "height", h, true);
        if (ok) {
            if (w <= 0 || h <= 0) {
                error(e.line, "<rect> width and height must be positive");
                return;
            }
            if (e.attr("rx") || e.attr("ry"))
                warn("<rect> rounded corners (rx, ry) are drawn square");
            std::vector<V2> pts = {{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}, {x, y}};
            emit(pts, true, m);
        }
    } else if (e.name == "circle") {
        double cx, cy, r;
        bool ok = length(e, "cx", cx, false);
        ok &= length(e, "cy", cy, false);
        ok &= length(e, "r", r, true);
        if (ok) {
            if (r <= 0) {
                error(e.line, "<circle> r must be positive");
                return;
            }
            ellipse({cx, cy}, r, r, m);
        }
    } else if (e.name == "ellipse") {
        double cx, cy, rx, ry;
        bool ok = length(e, "cx", cx, false);
        ok &= length(e, "cy", cy, false);
        ok &= length(e, "rx", rx, true);
        ok &= length(e, "ry", ry, true);
        if (ok) {
            if (rx <= 0 || ry <= 0) {
                error(e.line, "<ellipse> rx and ry must be positive");
                return;
            }
            ellipse({cx, cy}, rx, ry, m);
        }
    }
}

bool hidden(const XmlElement& e) {
    if (const std::string* d = e.attr("display"); d && *d == "none")
        return true;
    if (const std::string* st = e.attr("style")) {
        std::string s;
        for (char c : *st)
            if (!std::isspace(static_cast<unsigned char>(c)))
                s += c;
        return s.find("display:none") != std::string::npos;
    }
    return false;
}

void Importer::start(const XmlElement& e, bool selfClosing) {
    static const std::set<std::string> notDrawn = {"defs",    "clipPath",       "mask",           "symbol",   "marker",
                                                   "pattern", "title",          "desc",           "metadata", "style",
                                                   "script",  "linearGradient", "radialGradient", "filter"};
    static const std::set<std::string> shapes = {"path", "polyline", "polygon", "line", "rect", "circle", "ellipse"};
    const bool skip = skipDepth_ > 0 || notDrawn.count(e.name) || hidden(e) || e.name == "text" || e.name == "image" ||
                      e.name == "use" || e.name == "foreignObject";
    if (skipDepth_ == 0 && (e.name == "text" || e.name == "image" || e.name == "use" || e.name == "foreignObject"))
        warn("<" + e.name + "> is not imported");
    if (!sawRoot_) {
        if (e.name != "svg") {
            error(e.line, "the root element is <" + e.name + ">, not <svg>");
            sawRoot_ = true;
            skipDepth_ = 1 << 20;
            return;
        }
        sawRoot_ = true;
        rootViewport(e);
    }
    Affine m = stack_.empty() ? base_ : stack_.back().second;
    if (!skip) {
        if (!parseTransform(e, m))
            m = stack_.empty() ? base_ : stack_.back().second;
        else if (shapes.count(e.name))
            shape(e, m);
    }
    if (selfClosing)
        return;
    if (skip)
        ++skipDepth_;
    stack_.emplace_back(e.name, m);
    if (skip)
        stack_.back().first = "\x01" + e.name; // marks a skipped element: its end restores skipDepth_
}

void Importer::end(const std::string& name, std::size_t line) {
    if (stack_.empty()) {
        error(line, "</" + name + "> closes nothing");
        return;
    }
    std::string open = stack_.back().first;
    const bool skipped = !open.empty() && open[0] == '\x01';
    if (skipped)
        open.erase(0, 1);
    if (open != name) {
        error(line, "</" + name + "> closes <" + open + ">");
        return;
    }
    if (skipped)
        --skipDepth_;
    stack_.pop_back();
}

// The reading position in the SVG text and its line.
struct XmlCursor {
    std::string_view t;
    std::size_t i = 0, line = 1;
    void advanceTo(std::size_t j) {
        line +=
            static_cast<std::size_t>(std::count(t.begin() + static_cast<std::ptrdiff_t>(i),
                                                t.begin() + static_cast<std::ptrdiff_t>(std::min(j, t.size())), '\n'));
        i = j;
    }
    void skipSpace(std::size_t& j) const {
        while (j < t.size() && std::isspace(static_cast<unsigned char>(t[j])))
            ++j;
    }
};

void Importer::run(std::string_view t) {
    XmlCursor c{t};
    while (c.i < t.size()) {
        const std::size_t lt = t.find('<', c.i);
        if (lt == std::string_view::npos) {
            c.advanceTo(t.size());
            break;
        }
        c.advanceTo(lt);
        bool stop = false;
        if (skipMarkup(c, stop)) {
            if (stop)
                break;
            continue;
        }
        if (!tag(c))
            return;
    }
    if (!sawRoot_)
        error(c.line, "no <svg> element");
    else if (!stack_.empty())
        error(c.line, "<" + (stack_.back().first[0] == '\x01' ? stack_.back().first.substr(1) : stack_.back().first) +
                          "> is not closed at the end of the file");
}

// Comments, CDATA, processing instructions and the DOCTYPE at the cursor: skipped (true); `stop`
// when one is not closed (reported).
bool Importer::skipMarkup(XmlCursor& c, bool& stop) {
    const std::string_view t = c.t;
    const std::size_t startLine = c.line;
    auto skipPast = [&](std::string_view close, const char* what) {
        const std::size_t e = t.find(close, c.i);
        if (e == std::string_view::npos) {
            error(startLine, std::string(what) + " is not closed");
            c.advanceTo(t.size());
            stop = true;
            return true;
        }
        c.advanceTo(e + close.size());
        return true;
    };
    if (t.compare(c.i, 4, "<!--") == 0)
        return skipPast("-->", "comment");
    if (t.compare(c.i, 9, "<![CDATA[") == 0)
        return skipPast("]]>", "CDATA section");
    if (t.compare(c.i, 2, "<?") == 0)
        return skipPast("?>", "processing instruction");
    if (t.compare(c.i, 2, "<!") != 0)
        return false;
    // DOCTYPE, possibly with an internal subset in [ ]
    int depth = 0;
    std::size_t j = c.i + 2;
    for (; j < t.size(); ++j) {
        if (t[j] == '[')
            ++depth;
        else if (t[j] == ']')
            --depth;
        else if (t[j] == '>' && depth <= 0)
            break;
    }
    if (j >= t.size()) {
        error(startLine, "<!DOCTYPE is not closed");
        stop = true;
        return true;
    }
    c.advanceTo(j + 1);
    return true;
}

// An opening, closing or self-closing tag at the cursor, handed to start() or end(); false (reported)
// when it is malformed.
bool Importer::tag(XmlCursor& c) {
    const std::string_view t = c.t;
    const bool closing = c.i + 1 < t.size() && t[c.i + 1] == '/';
    std::size_t j = c.i + (closing ? 2 : 1);
    const std::size_t nameStart = j;
    while (j < t.size() && !std::isspace(static_cast<unsigned char>(t[j])) && t[j] != '>' && t[j] != '/')
        ++j;
    std::string name(t.substr(nameStart, j - nameStart));
    if (const std::size_t colon = name.find(':'); colon != std::string::npos && name.compare(0, colon, "svg") == 0)
        name.erase(0, colon + 1); // svg:path
    if (name.empty()) {
        error(c.line, "'<' without an element name");
        return false;
    }
    XmlElement e;
    e.name = name;
    e.line = c.line;
    bool selfClosing = false;
    for (;;) {
        c.skipSpace(j);
        if (j >= t.size()) {
            error(e.line, "<" + name + "> is not closed");
            return false;
        }
        if (t[j] == '>') {
            ++j;
            break;
        }
        if (t[j] == '/' && j + 1 < t.size() && t[j + 1] == '>') {
            selfClosing = true;
            j += 2;
            break;
        }
        if (!attribute(c, j, e, closing))
            return false;
    }
    c.advanceTo(j);
    if (closing)
        end(name, e.line);
    else
        start(e, selfClosing);
    return true;
}

// One key="value" at j into e's attributes (entities decoded, "svg:" dropped); false (reported)
// when malformed.
bool Importer::attribute(XmlCursor& c, std::size_t& j, XmlElement& e, bool closing) {
    const std::string_view t = c.t;
    const std::string& name = e.name;
    if (closing) {
        error(e.line, "</" + name + "> has attributes");
        return false;
    }
    const std::size_t keyStart = j;
    while (j < t.size() && t[j] != '=' && t[j] != '>' && !std::isspace(static_cast<unsigned char>(t[j])))
        ++j;
    const std::string key(t.substr(keyStart, j - keyStart));
    c.skipSpace(j);
    if (j >= t.size() || t[j] != '=') {
        error(e.line, "<" + name + "> attribute '" + key + "' has no value");
        return false;
    }
    ++j;
    c.skipSpace(j);
    if (j >= t.size() || (t[j] != '"' && t[j] != '\'')) {
        error(e.line, "<" + name + "> attribute '" + key + "': value must be quoted");
        return false;
    }
    const char q = t[j];
    const std::size_t valueEnd = t.find(q, j + 1);
    if (valueEnd == std::string_view::npos) {
        error(e.line, "<" + name + "> attribute '" + key + "': quote is not closed");
        return false;
    }
    std::string k = key;
    if (k.rfind("svg:", 0) == 0)
        k.erase(0, 4);
    e.attrs[k] = decodeEntities(t.substr(j + 1, valueEnd - j - 1));
    j = valueEnd + 1;
    return true;
}

Sketch Importer::result() const {
    Sketch sketch;
    const std::size_t slash = source_.find_last_of('/');
    sketch.name = slash == std::string::npos ? source_ : source_.substr(slash + 1);
    std::vector<SketchPolyline> lines = lines_;
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (SketchPolyline& p : lines)
        for (V2& q : p.points) {
            if (opt_.flipY)
                q.y() = -q.y();
            lo = lo.cwiseMin(q);
            hi = hi.cwiseMax(q);
        }
    V2 shift = opt_.offsetMm;
    if (opt_.centre && !lines.empty())
        shift -= (lo + hi) / 2;
    for (SketchPolyline& p : lines) {
        for (V2& q : p.points)
            q += shift;
        sketch.shapes.push_back(std::move(p));
    }
    return sketch;
}

} // namespace

SvgImport importSvg(std::string_view text, const SvgImportOptions& options, const std::string& sourceName) {
    SvgImport out;
    Importer imp(options, sourceName, out);
    imp.run(text);
    if (out.errors.empty())
        out.sketch = imp.result();
    return out;
}

SvgImport importSvgFile(const std::string& path, const SvgImportOptions& options) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        SvgImport out;
        out.errors.push_back({path, 0, 0, "", "cannot open"});
        return out;
    }
    std::ostringstream os;
    os << in.rdbuf();
    return importSvg(os.str(), options, path);
}

} // namespace delta
