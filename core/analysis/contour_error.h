// Contour error: how far a measured trace of the effector left the commanded path of a core::Program.
//
// The commanded path is the program's moves in order as straight segments (G2/G3 arrive as the
// parser's chords, so an arc is judged against its chords, which lie within the parser's
// arcToleranceMm of the true arc). A segment runs from Program::positionBefore(i) to the step's
// target; a Home step starts a new piece (where homing goes is not commanded); zero-length moves
// are left out. A *drawing* segment is a StepKind::Move with rapid == false (G1, and G2/G3 chords):
// G0 travel and the parser's PenDown / PenUp (moves that change only Z) are not drawing.
//
// Method (fast and never worse than the searched set): the trace follows the path in order, so
// each sample is compared with a window of segments around a cursor (windowSegments before and
// after it); the cursor moves to the sample's nearest segment. The first sample, and any sample
// whose nearest distance in the window exceeds relocateMm, is compared with every segment instead
// (a jump, a lost cursor). The distance reported is the exact Euclidean distance to the nearest
// segment of the searched set, so it is never larger than the true nearest distance within that
// set (it can only be larger than the global nearest when a far segment of another part of the
// path passes closer and lies outside the window). Cost: O(samples × window) plus O(segments)
// per relocation.
#pragma once

#include "core/base/error.h"
#include "core/program/program.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace delta {

// One measured sample: time [s] and the effector's position in the robot frame [mm].
struct TraceSample {
    double tS = 0;
    Eigen::Vector3d posMm{0, 0, 0};
};

struct ContourOptions {
    int windowSegments = 64;       // segments searched on each side of the cursor
    double relocateMm = 2.0;       // a nearest distance beyond this in the window: search all segments
    double reachToleranceMm = 0.1; // a commanded point no sample came this near is reported as missed
    double cornerMinDeg = 20;      // a turn between two drawing segments sharper than this is a corner
    double cornerRadiusMm = 2.0;   // samples this near a corner count for its overshoot
    int worstPlaces = 10;          // how many worst places (one per source line) to report
};

// RMS, 95th percentile (nearest rank: the value at rank ceil(0.95 n) of the sorted distances) and
// maximum of a set of distances [mm].
struct ContourFigures {
    std::size_t samples = 0;
    double rmsMm = 0;
    double p95Mm = 0;
    double maxMm = 0;
};

// One sample's result: the distance to the nearest segment of the searched set [mm], that
// segment's index into ContourReport::segments, and whether it is a drawing segment.
struct SampleContour {
    double distanceMm = 0;
    std::uint32_t segment = 0;
    bool drawing = false;
};

struct ContourSegment {
    Eigen::Vector3d fromMm{0, 0, 0};
    Eigen::Vector3d toMm{0, 0, 0};
    std::uint32_t line = 0; // the step's source line (0 when it has none)
    std::uint32_t step = 0; // index into Program::steps
    bool drawing = false;
};

// A worst place: the sample with the largest distance among those whose nearest segment comes
// from source line `line`; one entry per line, largest first.
struct ContourPlace {
    std::uint32_t line = 0;
    std::size_t sample = 0;
    double tS = 0;
    Eigen::Vector3d posMm{0, 0, 0};
    double distanceMm = 0;
};

// A corner of the drawing path: where two consecutive drawing segments meet at a turn sharper than
// cornerMinDeg. overshootMm: the largest distance to the path of the samples within cornerRadiusMm
// of the corner that lie on its outer side ((sample − corner)·(u − v) > 0, u and v the incoming and
// outgoing unit directions); 0 when none does. closestMm: the nearest any sample came to the corner
// point (unknown, i.e. nullopt, when no sample was compared with it). line: the incoming move's.
struct ContourCorner {
    Eigen::Vector3d atMm{0, 0, 0};
    std::uint32_t line = 0;
    double turnDeg = 0;
    double overshootMm = 0;
    std::optional<double> closestMm;
};

// A commanded point (an end of a drawing segment) that no sample came within reachToleranceMm of.
// closestMm: the nearest a compared sample came (nullopt: none was compared with it).
struct MissedPoint {
    Eigen::Vector3d atMm{0, 0, 0};
    std::uint32_t line = 0; // the source line of the drawing move that ends there (or starts, for a run's first point)
    std::optional<double> closestMm;
};

struct ContourReport {
    std::vector<ContourSegment> segments;
    std::vector<SampleContour> samples;    // one per trace sample, in order
    ContourFigures all;                    // every sample against every move
    std::optional<ContourFigures> drawing; // the samples whose nearest segment is a drawing one; none: no such sample
    std::vector<ContourPlace> worst;       // at most worstPlaces, largest first
    std::vector<ContourCorner> corners;    // in path order
    std::optional<double> maxOvershootMm;  // the largest corner overshoot; none when the path has no corner
    std::vector<MissedPoint> missed;       // in path order
    double jobS = 0;                       // the trace's span: last sample's time − first's
    std::size_t relocations = 0;           // samples compared with every segment (the first included)
};

struct ContourResult {
    std::optional<ContourReport> report; // set when the input was valid
    Error error;                         // otherwise: field ("trace", "trace[i].t_s", "program") and why
    bool ok() const { return report.has_value(); }
};

// The trace must have at least one sample, finite values and strictly increasing times; the
// program at least one move of non-zero length; the options positive (window ≥ 1).
ContourResult contourError(const Program& program, const std::vector<TraceSample>& trace,
                           const ContourOptions& options = {});

} // namespace delta
