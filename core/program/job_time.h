// JobTime: how long the robot takes for a job, planned offline with the firmware's own rules
// (core/portable/motion_plan.h) and limits.
//
// The firmware plans each G0/G1 at its feed capped by M1105 V and R (runner speed), with
// trapezoids at A and junction look-ahead over its planner's slots; the move being executed is
// locked, the ones behind it re-planned at every append. JobTime runs the same planner over the
// job's moves, as the firmware receives them from a host that keeps its queue full: a move is
// locked when the one before it ends (the queue full behind it), the first of a run once half the
// queue is there (the firmware's hold-back), and a command that waits for the motion (G4, M400,
// G28, G92, M18/M84) lets the queue drain to rest first; G4, M400 and M18/M84 then wait for the
// runners to settle (at least M1106 S). Time is the planner's; what it does not cover is counted
// and said: G28's homing time (homings()) is not estimated.
#pragma once

#include "core/portable/delta_kinematics.h"
#include "core/portable/motion_plan.h"
#include "core/program/program.h"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace delta {

// What the firmware plans with, as it reported it (M503: M665, M1105, M1106).
struct MachineMotion {
    portable::plan::Limits limits{};      // M1105 V A J R
    portable::Geometry<float> geometry{}; // M665: the columns (for the runner-speed cap)
    int plannerSlots = 8;                 // the firmware's look-ahead (DELTA_FW_PLANNER_SLOTS)
    // M1106 S: after moves, G4 and M400 wait until every runner has been within tolerance this
    // long. The least such a wait takes (a plant that overshoots takes longer).
    double settleS = 0;
    // A motion limit that would make the plan meaningless (≤ 0 or not a number), or empty.
    std::string invalid() const;
};

class JobTime {
public:
    static constexpr int kMaxSlots = 32;
    // startMm: the machine-frame point the first move starts from; homeMm: where G28 leaves it.
    JobTime(const MachineMotion& motion, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm);

    // The job in order, `line` its 1-based source line (non-decreasing). Targets in the machine
    // frame (G92 applied), feeds in mm/s (G0: rapid, at V).
    void move(const Eigen::Vector3d& targetMm, bool rapid, double feedMmPerS, std::uint64_t line);
    void dwell(double seconds, std::uint64_t line); // G4: the moves before it end first
    // M400, M18/M84 (settled: they wait for the runners to settle too), G92 (not): the moves
    // before it end.
    void waitForMotion(bool settled);
    void home(std::uint64_t line); // G28: its own time not estimated
    // A parsed step: moves, dwells and homing as above; the gripper (M280) waits, as the firmware
    // does, for the moves before it to end and the runners to settle; comments take no time.
    void add(const Step& step);
    // The end of the job: the queue drains. No more steps after it.
    void finish();

    // After finish(): the whole job [s] (without homing, see homings()).
    double totalS() const { return clockS_; }
    // After finish(): the time from source line `fromLine`, `lineDone` of it (0..1) done, to the
    // end of the job (from the next line that takes time when it takes none; 0 past the last).
    double remainingS(std::uint64_t fromLine, double lineDone = 0) const;
    // After finish(): the time source line `line` itself takes (0 for a line that takes none).
    double lineS(std::uint64_t line) const;
    // G28s in the job: their time is not in totalS().
    std::uint64_t homings() const { return homings_; }
    std::uint64_t moves() const { return moves_; }

private:
    struct Move : portable::plan::PlanMove {
        std::uint64_t line;
    };
    Move& at(int k) { return ring_[(head_ + k) % slots_]; }
    void replan();
    void runHead(); // the head move is executed: its time, then the next is locked
    // The queue runs to rest (then, with `settled`, the runners settle); false when it was empty.
    bool drain(bool holdBack = true, bool settled = false);
    void mark(std::uint64_t line);

    MachineMotion motion_;
    int slots_;
    Move ring_[kMaxSlots];
    int head_ = 0, count_ = 0;
    bool locked_ = false;
    float end_[3];
    Eigen::Vector3d homeMm_;
    double clockS_ = 0;
    std::uint64_t homings_ = 0, moves_ = 0;
    bool finished_ = false;
    // (source line, the time it starts) for every line that takes time, in order.
    std::vector<std::pair<std::uint64_t, double>> starts_;
};

} // namespace delta
