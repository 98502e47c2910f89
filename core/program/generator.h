// Program generators: a sketch to a pen-drawing program, a pick-and-place list to a gripper program (M280).
#pragma once

#include "core/program/program.h"
#include "core/program/sketch.h"

#include <string>
#include <vector>

namespace delta {

// Pen-up travel in XY from the start through every stroke [mm].
struct TravelReport {
    double givenOrderMm = 0;       // strokes as they are in the sketch
    double nearestNeighbourMm = 0; // after the greedy pass
    double twoOptMm = 0;           // after 2-opt
    double optimisedMm = 0;        // after choosing where closed strokes start (what the program does)
    std::size_t strokes = 0;
    std::size_t penLifts = 0;
};

struct DrawingProgram {
    Program program;
    TravelReport travel;
};

// Strokes with pen lifts between them: pen up (rapid, travel feed), rapid to the stroke's start,
// pen down (pen feed), linear moves along it (draw feed); pen up at the end. `startMm` is where
// the effector is before the program, `homeMm` where G28 leaves it.
DrawingProgram generateDrawing(const Sketch& sketch, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm);
DrawingProgram generateDrawing(const std::vector<Stroke>& strokes, const DrawingOptions& options,
                               const std::string& name, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm);

// One object: where it is picked up and where it is put down (the gripper's closing point) [mm].
struct PickPlaceItem {
    Eigen::Vector3d pickMm{0, 0, 0};
    Eigen::Vector3d placeMm{0, 0, 0};
    std::string label;
};

struct PickPlaceOptions {
    double approachHeightMm = 40;   // straight down from this far above pick and place points
    double gripAngleDeg = 100;      // M280 S for closing on an object (thesis commandType 2)
    double releaseAngleDeg = 40;    // M280 S for opening (thesis commandType 3)
    int servo = 0;                  // M280 P
    double dwellS = 0.5;            // after every grip and release: the servo settles
    double travelFeedMmPerS = 80;   // rapid moves between approach points
    double approachFeedMmPerS = 20; // the vertical approach and retreat
    bool homeFirst = true;
    bool operator==(const PickPlaceOptions&) const = default;
};

struct PickPlaceJob {
    static constexpr int kFormatVersion = 1;
    std::string name = "pick and place";
    std::vector<PickPlaceItem> items;
    PickPlaceOptions options;
};

// Thesis §6 commandType made explicit: every position is a move (1: continue), the gripper closes
// (2: grip) and opens (3: release) as their own steps, each followed by a dwell.
Program generatePickPlace(const PickPlaceJob& job, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm);

struct PickPlaceLoad {
    std::optional<PickPlaceJob> job;
    std::vector<Error> errors; // as SketchLoad's
};
PickPlaceLoad pickPlaceFromJson(const std::string& text, const std::string& sourceName = "<text>");
PickPlaceLoad loadPickPlaceFile(const std::string& path);
std::string pickPlaceToJson(const PickPlaceJob& job);
// Writes pickPlaceToJson(job) atomically (core/base/atomic_file.h); empty on success, else why.
std::string savePickPlaceFile(const PickPlaceJob& job, const std::string& path);

} // namespace delta
