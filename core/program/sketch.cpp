// Sketch flattening: shapes to strokes, arcs to chords within a tolerance.
#include "core/program/sketch.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace delta {

// A chord spanning φ on radius r lies at most r(1 − cos(φ/2)) from the arc.
int arcSegments(double radiusMm, double sweepRad, double toleranceMm) {
    const double r = std::abs(radiusMm);
    const double sweep = std::abs(sweepRad);
    if (!(r > 0) || !(sweep > 0))
        return 1;
    const double maxStep =
        toleranceMm >= r ? std::numbers::pi / 2 : std::min(std::numbers::pi / 2, 2 * std::acos(1 - toleranceMm / r));
    const double n = std::ceil(sweep / maxStep - 1e-12);
    return static_cast<int>(std::clamp(n, 1.0, 1e6));
}

namespace {

Stroke arcStroke(const Eigen::Vector2d& c, double r, double a0, double sweep, double tol) {
    const int n = arcSegments(r, sweep, tol);
    Stroke s;
    s.reserve(static_cast<std::size_t>(n) + 1);
    for (int k = 0; k <= n; ++k) {
        const double a = a0 + sweep * k / n;
        s.emplace_back(c.x() + r * std::cos(a), c.y() + r * std::sin(a));
    }
    return s;
}

struct Flattener {
    double tol;
    Stroke operator()(const SketchPolyline& p) const {
        Stroke s = p.points;
        if (p.closed && s.size() > 1 && s.front() != s.back())
            s.push_back(s.front());
        return s;
    }
    Stroke operator()(const SketchLine& l) const { return {l.from, l.to}; }
    Stroke operator()(const SketchRect& r) const {
        const Eigen::Vector2d c = r.corner;
        return {c, c + Eigen::Vector2d(r.widthMm, 0), c + Eigen::Vector2d(r.widthMm, r.heightMm),
                c + Eigen::Vector2d(0, r.heightMm), c};
    }
    Stroke operator()(const SketchCircle& c) const {
        Stroke s = arcStroke(c.centre, c.radiusMm, 0, 2 * std::numbers::pi, tol);
        s.back() = s.front(); // closed exactly
        return s;
    }
    Stroke operator()(const SketchArc& a) const { return arcStroke(a.centre, a.radiusMm, a.startRad, a.sweepRad, tol); }
};

} // namespace

Stroke flatten(const SketchShape& shape, double toleranceMm) {
    return std::visit(Flattener{toleranceMm}, shape);
}

std::vector<Stroke> flatten(const Sketch& sketch, double toleranceMm) {
    std::vector<Stroke> out;
    out.reserve(sketch.shapes.size());
    for (const SketchShape& shape : sketch.shapes) {
        Stroke s = flatten(shape, toleranceMm);
        if (s.size() >= 2)
            out.push_back(std::move(s));
    }
    return out;
}

SketchRect rectThrough(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    SketchRect r;
    r.corner = {std::min(a.x(), b.x()), std::min(a.y(), b.y())};
    r.widthMm = std::abs(b.x() - a.x());
    r.heightMm = std::abs(b.y() - a.y());
    return r;
}

SketchCircle circleThrough(const Eigen::Vector2d& centre, const Eigen::Vector2d& onCircle) {
    const Eigen::Vector2d d = onCircle - centre;
    return {centre, std::hypot(d.x(), d.y())};
}

void translate(SketchShape& shape, const Eigen::Vector2d& deltaMm) {
    struct Mover {
        const Eigen::Vector2d& d;
        void operator()(SketchPolyline& p) const {
            for (Eigen::Vector2d& q : p.points)
                q += d;
        }
        void operator()(SketchLine& l) const {
            l.from += d;
            l.to += d;
        }
        void operator()(SketchRect& r) const { r.corner += d; }
        void operator()(SketchCircle& c) const { c.centre += d; }
        void operator()(SketchArc& a) const { a.centre += d; }
    };
    std::visit(Mover{deltaMm}, shape);
}

} // namespace delta
