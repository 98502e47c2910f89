// Contour error of a trace against a program's commanded path (see contour_error.h for the method).
#include "core/analysis/contour_error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace delta {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

// A segment ready for distance queries, with the nearest any compared sample came to its ends.
struct Seg {
    Eigen::Vector3d a, d; // from, to − from
    double invLen2 = 0;
    double closestFrom = kInf, closestTo = kInf;
    int corner = -1; // index into the corners whose point is this segment's start, or −1
};

double pointSegment(const Seg& s, const Eigen::Vector3d& p) {
    const double t = std::clamp((p - s.a).dot(s.d) * s.invLen2, 0.0, 1.0);
    return (s.a + t * s.d - p).norm();
}

std::vector<ContourSegment> segmentsOf(const Program& program) {
    std::vector<ContourSegment> out;
    Eigen::Vector3d at = program.startMm;
    for (std::size_t i = 0; i < program.steps.size(); ++i) {
        const Step& s = program.steps[i];
        if (s.kind == StepKind::Home)
            at = program.homeMm;
        if (!s.isMove())
            continue;
        if ((s.target - at).squaredNorm() > 0)
            out.push_back({at, s.target, s.line, static_cast<std::uint32_t>(i), s.kind == StepKind::Move && !s.rapid});
        at = s.target;
    }
    return out;
}

bool contiguous(const ContourSegment& a, const ContourSegment& b) {
    return a.drawing && b.drawing && a.toMm == b.fromMm;
}

// Corners between consecutive drawing segments; marks each on the segment it starts.
std::vector<ContourCorner> cornersOf(const std::vector<ContourSegment>& segs, std::vector<Seg>& q,
                                     std::vector<Eigen::Vector3d>& outer, double minDeg) {
    std::vector<ContourCorner> out;
    for (std::size_t j = 1; j < segs.size(); ++j) {
        if (!contiguous(segs[j - 1], segs[j]))
            continue;
        const Eigen::Vector3d u = (segs[j - 1].toMm - segs[j - 1].fromMm).normalized();
        const Eigen::Vector3d v = (segs[j].toMm - segs[j].fromMm).normalized();
        const double turnDeg = std::acos(std::clamp(u.dot(v), -1.0, 1.0)) * 180 / kPi;
        if (turnDeg <= minDeg)
            continue;
        q[j].corner = static_cast<int>(out.size());
        out.push_back({segs[j].fromMm, segs[j - 1].line, turnDeg, 0, std::nullopt});
        outer.push_back(u - v);
    }
    return out;
}

ContourFigures figuresOf(std::vector<double> d) {
    ContourFigures f;
    f.samples = d.size();
    if (d.empty())
        return f;
    double sum2 = 0;
    for (double x : d)
        sum2 += x * x;
    f.rmsMm = std::sqrt(sum2 / static_cast<double>(d.size()));
    const std::size_t rank = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(d.size())));
    const auto k = d.begin() + static_cast<std::ptrdiff_t>(std::max<std::size_t>(rank, 1) - 1);
    std::nth_element(d.begin(), k, d.end());
    f.p95Mm = *k;
    f.maxMm = *std::max_element(d.begin(), d.end());
    return f;
}

std::optional<Error> invalidInput(const Program& program, const std::vector<TraceSample>& trace,
                                  const ContourOptions& o) {
    auto err = [](std::string field, std::string why) { return Error{{}, 0, 0, std::move(field), std::move(why)}; };
    if (o.windowSegments < 1 || !(o.relocateMm > 0) || !(o.reachToleranceMm > 0) || !(o.cornerRadiusMm > 0) ||
        !(o.cornerMinDeg >= 0) || o.worstPlaces < 0)
        return err("options", "windowSegments must be >= 1, the distances > 0, cornerMinDeg and worstPlaces >= 0");
    if (trace.empty())
        return err("trace", "the trace has no samples");
    for (std::size_t i = 0; i < trace.size(); ++i) {
        const std::string at = "trace[" + std::to_string(i) + "]";
        if (!std::isfinite(trace[i].tS))
            return err(at + ".t_s", "the time is not a finite number");
        if (!trace[i].posMm.allFinite())
            return err(at + ".pos_mm", "a coordinate is not a finite number");
        if (i > 0 && !(trace[i].tS > trace[i - 1].tS))
            return err(at + ".t_s", "the time " + std::to_string(trace[i].tS) +
                                        " s is not after the previous sample's " + std::to_string(trace[i - 1].tS) +
                                        " s");
    }
    if (segmentsOf(program).empty())
        return err("program", "the program has no move of non-zero length (no commanded path)");
    return std::nullopt;
}

// The analysis state: the segments, the cursor, and what each sample found.
class Tracer {
public:
    Tracer(const std::vector<ContourSegment>& segs, const ContourOptions& o) : o_(o) {
        q_.reserve(segs.size());
        for (const ContourSegment& s : segs) {
            const Eigen::Vector3d d = s.toMm - s.fromMm;
            q_.push_back({s.fromMm, d, 1.0 / d.squaredNorm()});
        }
    }
    std::vector<Seg>& segs() { return q_; }
    std::vector<Eigen::Vector3d>& outer() { return outer_; }
    std::size_t relocations = 0;

    // The nearest segment in the window around the cursor (every segment for the first sample or
    // when the window's nearest is beyond relocateMm); the corners' overshoots are updated.
    SampleContour place(const Eigen::Vector3d& p, std::vector<ContourCorner>& corners, bool first) {
        const std::size_t n = q_.size();
        const std::size_t w = static_cast<std::size_t>(o_.windowSegments);
        std::size_t lo = first ? 0 : (cursor_ > w ? cursor_ - w : 0);
        std::size_t hi = first ? n - 1 : std::min(n - 1, cursor_ + w);
        double best = search(p, lo, hi);
        if (first) {
            ++relocations;
        } else if (best > o_.relocateMm && (lo > 0 || hi < n - 1)) {
            lo = 0;
            hi = n - 1;
            best = search(p, lo, hi);
            ++relocations;
        }
        for (std::size_t j = lo; j <= hi; ++j) {
            const int c = q_[j].corner;
            if (c < 0 || (p - q_[j].a).norm() > o_.cornerRadiusMm || (p - q_[j].a).dot(outer_[c]) <= 0)
                continue;
            corners[c].overshootMm = std::max(corners[c].overshootMm, best);
        }
        return {best, static_cast<std::uint32_t>(cursor_), false};
    }

private:
    double search(const Eigen::Vector3d& p, std::size_t lo, std::size_t hi) {
        double best = kInf;
        for (std::size_t j = lo; j <= hi; ++j) {
            Seg& s = q_[j];
            const double d = pointSegment(s, p);
            if (d < best) {
                best = d;
                cursor_ = j;
            }
            s.closestFrom = std::min(s.closestFrom, (p - s.a).norm());
            s.closestTo = std::min(s.closestTo, (p - s.a - s.d).norm());
        }
        return best;
    }

    const ContourOptions& o_;
    std::vector<Seg> q_;
    std::vector<Eigen::Vector3d> outer_;
    std::size_t cursor_ = 0;
};

std::optional<double> known(double d) {
    return d < kInf ? std::optional<double>(d) : std::nullopt;
}

// The commanded points (ends of drawing segments, and a drawing run's first point) never reached.
std::vector<MissedPoint> missedOf(const std::vector<ContourSegment>& segs, const std::vector<Seg>& q, double tol) {
    std::vector<MissedPoint> out;
    for (std::size_t j = 0; j < segs.size(); ++j) {
        if (!segs[j].drawing)
            continue;
        const bool runStart = j == 0 || !contiguous(segs[j - 1], segs[j]);
        // A run's first point is also the end of the segment before it when that one reaches it.
        const double before = j > 0 && segs[j - 1].toMm == segs[j].fromMm ? q[j - 1].closestTo : kInf;
        if (runStart && !(std::min(q[j].closestFrom, before) <= tol))
            out.push_back({segs[j].fromMm, segs[j].line, known(std::min(q[j].closestFrom, before))});
        const double after = j + 1 < segs.size() && segs[j + 1].fromMm == segs[j].toMm ? q[j + 1].closestFrom : kInf;
        const double reach = std::min(q[j].closestTo, after);
        if (!(reach <= tol))
            out.push_back({segs[j].toMm, segs[j].line, known(reach)});
    }
    return out;
}

std::vector<ContourPlace> worstOf(const ContourReport& r, const std::vector<TraceSample>& trace, int count) {
    std::vector<ContourPlace> byLine;
    std::vector<std::size_t> slot; // line → index into byLine, grown on demand
    for (std::size_t i = 0; i < r.samples.size(); ++i) {
        const std::uint32_t line = r.segments[r.samples[i].segment].line;
        if (slot.size() <= line)
            slot.resize(line + 1, SIZE_MAX);
        if (slot[line] == SIZE_MAX) {
            slot[line] = byLine.size();
            byLine.push_back({line, i, trace[i].tS, trace[i].posMm, r.samples[i].distanceMm});
        } else if (r.samples[i].distanceMm > byLine[slot[line]].distanceMm) {
            byLine[slot[line]] = {line, i, trace[i].tS, trace[i].posMm, r.samples[i].distanceMm};
        }
    }
    std::stable_sort(byLine.begin(), byLine.end(),
                     [](const ContourPlace& a, const ContourPlace& b) { return a.distanceMm > b.distanceMm; });
    if (byLine.size() > static_cast<std::size_t>(count))
        byLine.resize(static_cast<std::size_t>(count));
    return byLine;
}

} // namespace

ContourResult contourError(const Program& program, const std::vector<TraceSample>& trace,
                           const ContourOptions& options) {
    if (std::optional<Error> e = invalidInput(program, trace, options))
        return {std::nullopt, *e};
    ContourReport r;
    r.segments = segmentsOf(program);
    Tracer tracer(r.segments, options);
    r.corners = cornersOf(r.segments, tracer.segs(), tracer.outer(), options.cornerMinDeg);
    r.samples.reserve(trace.size());
    std::vector<double> all, drawing;
    all.reserve(trace.size());
    for (std::size_t i = 0; i < trace.size(); ++i) {
        SampleContour s = tracer.place(trace[i].posMm, r.corners, i == 0);
        s.drawing = r.segments[s.segment].drawing;
        r.samples.push_back(s);
        all.push_back(s.distanceMm);
        if (s.drawing)
            drawing.push_back(s.distanceMm);
    }
    r.all = figuresOf(std::move(all));
    if (!drawing.empty())
        r.drawing = figuresOf(std::move(drawing));
    for (std::size_t j = 0; j < r.segments.size(); ++j)
        if (const int c = tracer.segs()[j].corner; c >= 0)
            r.corners[static_cast<std::size_t>(c)].closestMm =
                known(std::min(tracer.segs()[j].closestFrom, tracer.segs()[j - 1].closestTo));
    for (const ContourCorner& c : r.corners)
        r.maxOvershootMm = std::max(r.maxOvershootMm.value_or(0), c.overshootMm);
    r.missed = missedOf(r.segments, tracer.segs(), options.reachToleranceMm);
    r.worst = worstOf(r, trace, options.worstPlaces);
    r.jobS = trace.back().tS - trace.front().tS;
    r.relocations = tracer.relocations;
    return {std::move(r), {}};
}

} // namespace delta
