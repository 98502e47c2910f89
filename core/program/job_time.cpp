// JobTime: the firmware's planner run offline over a job (core/portable/motion_plan.h), with its limits and hold-back.
#include "core/program/job_time.h"

#include <algorithm>
#include <cmath>

namespace delta {

namespace {
// The firmware holds a short run back until no move was appended for this long (firmware.cpp,
// the release at the end of poll(): more than 20 ms, in whole control ticks of 1 ms).
constexpr double kHoldBackS = 0.021;

bool positive(float v) {
    return std::isfinite(v) && v > 0;
}
} // namespace

std::string MachineMotion::invalid() const {
    if (!positive(limits.maxSpeedMmPerS))
        return "speed limit V";
    if (!positive(limits.accelMmPerS2))
        return "acceleration A";
    if (!(std::isfinite(limits.junctionDeviationMm) && limits.junctionDeviationMm >= 0))
        return "junction deviation J";
    if (!positive(limits.runnerMaxMmPerS))
        return "runner speed R";
    if (!(std::isfinite(settleS) && settleS >= 0))
        return "settle time";
    if (plannerSlots < 1 || plannerSlots > JobTime::kMaxSlots)
        return "planner slots";
    for (const auto& c : geometry.column)
        if (!positive(c.linkMm))
            return "link length";
    return {};
}

JobTime::JobTime(const MachineMotion& motion, const Eigen::Vector3d& startMm, const Eigen::Vector3d& homeMm)
    : motion_(motion), slots_(std::clamp(motion.plannerSlots, 1, kMaxSlots)), homeMm_(homeMm) {
    for (int i = 0; i < 3; ++i)
        end_[i] = float(startMm[i]);
}

void JobTime::replan() {
    portable::plan::replan<Move>([this](uint8_t k) -> Move& { return at(k); }, uint8_t(count_), locked_);
}

void JobTime::mark(std::uint64_t line) {
    if (starts_.empty() || starts_.back().first != line)
        starts_.emplace_back(line, clockS_);
}

void JobTime::runHead() {
    Move& m = at(0);
    mark(m.line);
    clockS_ += double(m.total);
    head_ = (head_ + 1) % slots_;
    --count_;
    locked_ = count_ > 0; // the next move starts as this one ends, with the plan it has now
}

bool JobTime::drain(bool holdBack, bool settled) {
    if (count_ == 0)
        return false;
    // A run shorter than half the queue waits for the hold-back to lapse before it starts (at the
    // end of the job it starts at once: no command is left in the firmware's buffer).
    if (!locked_) {
        mark(at(0).line); // the run's first line waits from here
        if (holdBack && count_ < slots_ / 2)
            clockS_ += kHoldBackS;
        locked_ = true;
    }
    while (count_ > 0)
        runHead();
    locked_ = false;
    if (settled)
        clockS_ += motion_.settleS;
    return true;
}

void JobTime::move(const Eigen::Vector3d& targetMm, bool rapid, double feedMmPerS, std::uint64_t line) {
    float target[3];
    for (int i = 0; i < 3; ++i)
        target[i] = float(targetMm[i]);
    const float speed =
        portable::plan::moveSpeed(motion_.geometry, motion_.limits, end_, target, rapid, float(feedMmPerS));
    if (count_ == slots_)
        runHead(); // the firmware takes the move once a slot is free
    Move& m = at(count_);
    const Move* prev = count_ > 0 ? &at(count_ - 1) : nullptr;
    if (!portable::plan::setUp(m, prev, end_, target, speed, motion_.limits.accelMmPerS2,
                               motion_.limits.junctionDeviationMm))
        return;
    m.line = line;
    for (int i = 0; i < 3; ++i)
        end_[i] = target[i];
    ++count_;
    ++moves_;
    replan();
    if (!locked_ && count_ >= slots_ / 2)
        locked_ = true; // released: the first move of the run starts with what is queued now
}

void JobTime::dwell(double seconds, std::uint64_t line) {
    drain(true, true);
    mark(line);
    // The firmware counts a dwell in whole milliseconds (G4 P truncated to ms, S·1000).
    clockS_ += std::floor(seconds * 1000.0 + 1e-9) / 1000.0;
}

void JobTime::waitForMotion(bool settled) {
    drain(true, settled);
}

void JobTime::home(std::uint64_t line) {
    drain();
    mark(line);
    ++homings_;
    for (int i = 0; i < 3; ++i)
        end_[i] = float(homeMm_[i]);
}

void JobTime::add(const Step& s) {
    switch (s.kind) {
    case StepKind::Move:
    case StepKind::PenDown:
    case StepKind::PenUp:
        move(s.target, s.rapid, s.feedMmPerS, s.line);
        break;
    case StepKind::Dwell:
        dwell(s.dwellS, s.line);
        break;
    case StepKind::Home:
        home(s.line);
        break;
    case StepKind::GripperClose:
    case StepKind::GripperOpen: // M280 waits for the moves before it to end and the runners to settle
        drain(true, true);
        mark(s.line);
        break;
    case StepKind::Comment:
        break;
    }
}

void JobTime::finish() {
    if (finished_)
        return;
    drain(false);
    finished_ = true;
}

double JobTime::lineS(std::uint64_t line) const {
    const auto it = std::lower_bound(starts_.begin(), starts_.end(), line,
                                     [](const auto& s, std::uint64_t l) { return s.first < l; });
    if (it == starts_.end() || it->first != line)
        return 0;
    return (std::next(it) == starts_.end() ? clockS_ : std::next(it)->second) - it->second;
}

double JobTime::remainingS(std::uint64_t fromLine, double lineDone) const {
    const auto it = std::lower_bound(starts_.begin(), starts_.end(), fromLine,
                                     [](const auto& s, std::uint64_t l) { return s.first < l; });
    if (it == starts_.end())
        return 0;
    double left = clockS_ - it->second;
    if (it->first == fromLine)
        left -= std::clamp(lineDone, 0.0, 1.0) * lineS(fromLine);
    return std::max(0.0, left);
}

} // namespace delta
