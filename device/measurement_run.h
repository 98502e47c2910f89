// MeasurementRun: the robot part of the accuracy test (thesis §7.1) and of a calibration run, one service for the
// calibration panel and `deltactl accuracy`.
//
// Every target is checked against the workspace before anything is sent; a robot that is not homed
// is homed first; then one move after another, each to the next target once the robot is settled
// (idle, and the position read after the move is in): the counts it reports there are the sample.
// With the plant's true geometry (deltasim's --dump-params file) the measured position is the
// forward kinematics of those counts in it; without, the user measures it.
#pragma once

#include "core/calibration/accuracy.h"
#include "core/profile/robot_profile.h"
#include "device/result.h"

#include <QObject>
#include <QTimer>

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace delta::device {

class RobotSession;

class MeasurementRun : public QObject {
    Q_OBJECT
public:
    // Why a run stopped (for an exit code): the robot refused or raised an alarm, a target left the
    // workspace, the link dropped, a step took longer than stepTimeoutMs, no true position.
    enum class Stop { Refused, OutsideWorkspace, LinkLost, TimedOut, Failed };

    explicit MeasurementRun(RobotSession* session, QObject* parent = nullptr);

    // The first target outside the workspace of `profile`: "target (x, y, z): why"
    // (Failure::OutsideWorkspace); success when every one is inside.
    static Result checkTargets(const RobotProfile& profile, const std::vector<Eigen::Vector3d>& targets);

    // Starts a run over `targets` at feedMmPerS (mm/s). A target outside the workspace is refused
    // ("target (x, y, z): why", Failure::OutsideWorkspace) and nothing is sent; so is a run while one
    // runs or without a connected session (Failure::Refused).
    Result start(std::vector<Eigen::Vector3d> targets, double feedMmPerS, std::optional<RobotProfile> truth = {});
    bool running() const { return running_; }
    size_t total() const { return targets_.size(); }
    size_t done() const { return samples_.size(); } // targets measured so far
    const std::vector<AccuracySample>& samples() const { return samples_; }
    const std::vector<bool>& measured() const { return measured_; } // per sample: measured is the true position
    // The bound of each step (the home, each move): 180 s by default.
    void setStepTimeoutMs(int ms) { stepTimeoutMs_ = ms; }

signals:
    void homing();
    void moving(int index, int total); // the move to target `index` (0-based) of `total` was sent
    void sampled(const delta::AccuracySample& sample, bool measured);
    void finished();
    void failed(const QString& why, delta::device::MeasurementRun::Stop stop);

private:
    void next();
    void fail(const QString& why, Stop stop);
    void takeSample();

    RobotSession* session_;
    RobotProfile profile_;
    std::optional<RobotProfile> truth_;
    std::vector<Eigen::Vector3d> targets_;
    std::vector<AccuracySample> samples_;
    std::vector<bool> measured_;
    double feedMmPerS_ = 20;
    int stepTimeoutMs_ = 180000;
    QTimer stepTimer_;
    bool running_ = false;
    bool moving_ = false;
    bool homing_ = false;
};

} // namespace delta::device
