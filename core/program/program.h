// core::Program: the robot job as a list of steps (moves, pen, gripper, dwell, home, comments), each tied to its source
// line.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace delta {

// What a step does. Moves (Move, PenDown, PenUp) carry a target; PenDown/PenUp are moves that
// change only Z (the pen goes onto / off the paper), kept apart so that drawing and travel can be
// told apart without guessing from heights.
enum class StepKind : std::uint8_t {
    Move,         // straight move to `target` (rapid or linear, see `rapid`)
    PenDown,      // vertical move down onto the drawing surface
    PenUp,        // vertical move up off the drawing surface
    GripperClose, // grip: servo `servo` to `angleDeg` (the thesis' commandType 2)
    GripperOpen,  // release: servo `servo` to `angleDeg` (the thesis' commandType 3)
    Dwell,        // wait `dwellS` seconds
    Home,         // home all columns; afterwards the effector is at the home position
    Comment,      // a comment or label; `textIndex` points into Program::texts
};

const char* stepKindName(StepKind kind);

struct Step {
    StepKind kind = StepKind::Comment;
    bool rapid = false;              // moves: G0 (travel) rather than G1
    std::uint8_t servo = 0;          // gripper steps: servo index (M280 P)
    std::uint32_t line = 0;          // 1-based source line; 0 when the step has no source text
    Eigen::Vector3d target{0, 0, 0}; // moves: end point in the robot frame [mm]
    double feedMmPerS = 0;           // moves: feed along the path [mm/s]
    double angleDeg = 0;             // gripper steps: servo angle [deg], as M280 S
    double dwellS = 0;               // dwell [s]
    std::uint32_t textIndex = 0;     // comments: index into Program::texts

    bool isMove() const { return kind == StepKind::Move || kind == StepKind::PenDown || kind == StepKind::PenUp; }

    static Step move(const Eigen::Vector3d& target, double feedMmPerS, bool rapid, std::uint32_t line = 0);
    static Step pen(bool down, const Eigen::Vector3d& target, double feedMmPerS, bool rapid, std::uint32_t line = 0);
    static Step gripper(bool close, int servo, double angleDeg, std::uint32_t line = 0);
    static Step dwell(double seconds, std::uint32_t line = 0);
    static Step home(std::uint32_t line = 0);
};

// A program: the steps in order, the position the first move starts from, and the comment texts.
struct Program {
    std::vector<Step> steps;
    std::vector<std::string> texts;
    Eigen::Vector3d startMm{0, 0, 0}; // where the effector is before the first step
    Eigen::Vector3d homeMm{0, 0, 0};  // where a Home step leaves the effector

    void addComment(std::string_view text, std::uint32_t line = 0);
    std::string_view commentText(const Step& s) const { return texts[s.textIndex]; }

    // Length of all moves [mm], split into travel (rapid moves) and the rest.
    struct Lengths {
        double rapidMm = 0;
        double feedMm = 0;
    };
    Lengths lengths() const;

    // Where the effector is before step i (i == steps.size(): after the last step).
    Eigen::Vector3d positionBefore(std::size_t i) const;
};

// Compares two programs step by step: kinds, flags, servo, targets and numbers within `toleranceMm`
// (feeds, angles and dwell within the same absolute tolerance), comment texts exactly. Source lines
// are ignored. Returns an empty string when equal, else a description of the first difference.
std::string compareProgram(const Program& a, const Program& b, double toleranceMm = 1e-3);

} // namespace delta
