// MeasurementRun: one target after another, each when the robot is settled again (measurement_run.h).
#include "device/measurement_run.h"

#include "core/base/number_format.h"
#include "core/calibration/calibration.h"
#include "core/kinematics/kinematics.h"
#include "device/robot_session.h"

namespace delta::device {

namespace {
QString point(const Eigen::Vector3d& p) {
    const auto f = [](double v) { return QString::fromStdString(formatNumber(v, 3)); };
    return QStringLiteral("(%1, %2, %3)").arg(f(p.x()), f(p.y()), f(p.z()));
}
} // namespace

MeasurementRun::MeasurementRun(RobotSession* session, QObject* parent)
    : QObject(parent), session_(session), profile_(session ? session->profile() : RobotProfile{}) {
    stepTimer_.setSingleShot(true);
    connect(&stepTimer_, &QTimer::timeout, this, [this] {
        fail(QStringLiteral("did not finish within %1 s").arg(stepTimeoutMs_ / 1000.0), Stop::TimedOut);
    });
    if (!session_)
        return;
    connect(session_, &RobotSession::stateChanged, this, [this](RobotState) { next(); });
    connect(session_, &RobotSession::positionChanged, this, [this](const RobotPosition&) { next(); });
    connect(session_, &RobotSession::alarmRaised, this,
            [this](const AlarmInfo& a) { fail(QStringLiteral("alarm %1: %2").arg(a.code, a.text), Stop::Refused); });
    connect(session_, &RobotSession::commandFailed, this, [this](const QString& c, const QString& why) {
        fail(QStringLiteral("%1 failed: %2").arg(c, why), Stop::Refused);
    });
    connect(session_, &RobotSession::disconnected, this,
            [this](const QString& why) { fail(QStringLiteral("disconnected: %1").arg(why), Stop::LinkLost); });
}

Result MeasurementRun::checkTargets(const RobotProfile& profile, const std::vector<Eigen::Vector3d>& targets) {
    const Kinematics kin(profile);
    for (const Eigen::Vector3d& t : targets)
        if (const ReachCheck c = kin.check(t); c.reach != Reach::Ok)
            return Result::failure(
                QStringLiteral("target %1: %2")
                    .arg(point(t), QString::fromStdString(describeReach(profile, t, c.reach, c.column))),
                Failure::OutsideWorkspace);
    return Result::success();
}

Result MeasurementRun::start(std::vector<Eigen::Vector3d> targets, double feedMmPerS,
                             std::optional<RobotProfile> truth) {
    if (!session_ || session_->state() == RobotState::Disconnected)
        return Result::failure(QStringLiteral("cannot run the targets: not connected"), Failure::Refused);
    if (running_)
        return Result::failure(QStringLiteral("cannot run the targets: a run is under way"), Failure::Refused);
    if (targets.empty())
        return Result::failure(QStringLiteral("no targets to run"), Failure::BadArgument);
    if (!(feedMmPerS > 0))
        return Result::failure(QStringLiteral("the feed must be positive (mm/s)"), Failure::BadArgument);
    profile_ = session_->profile();
    if (Result r = checkTargets(profile_, targets); !r)
        return r;
    targets_ = std::move(targets);
    truth_ = std::move(truth);
    feedMmPerS_ = feedMmPerS;
    samples_.clear();
    measured_.clear();
    running_ = true;
    moving_ = homing_ = false;
    next();
    return Result::success();
}

void MeasurementRun::fail(const QString& why, Stop stop) {
    if (!running_)
        return;
    QString where;
    if (homing_)
        where = QStringLiteral("homing: ");
    else if (moving_)
        where = QStringLiteral("moving to %1: ").arg(point(targets_[samples_.size()]));
    running_ = moving_ = homing_ = false;
    stepTimer_.stop();
    emit failed(where + why, stop);
}

// The move to the current target has finished and its position read is in.
void MeasurementRun::takeSample() {
    const Eigen::Vector3d t = targets_[samples_.size()];
    AccuracySample s;
    s.target = t;
    if (const auto set = Kinematics(profile_).inverseCounts(t))
        for (int c = 0; c < kColumnCount; ++c)
            s.setPointCounts[c] = double((*set)[c]);
    const RobotPosition& p = session_->position();
    for (int c = 0; c < kColumnCount; ++c)
        s.reachedCounts[c] = double(p.counts[c]);
    const bool measured = truth_ && predictPosition(*truth_, s.reachedCounts, s.measured);
    samples_.push_back(s);
    measured_.push_back(measured);
    emit sampled(s, measured);
    if (truth_ && !measured)
        fail(QStringLiteral("the true geometry gives no position for the counts reached at %1").arg(point(t)),
             Stop::Failed);
}

void MeasurementRun::next() {
    if (!running_ || !session_->settled())
        return;
    stepTimer_.stop();
    if (moving_) {
        moving_ = false;
        takeSample();
        if (!running_)
            return;
    }
    homing_ = false;
    if (samples_.size() >= targets_.size()) {
        running_ = false;
        emit finished();
        return;
    }
    if (session_->homed() != Homed::Yes) {
        homing_ = true;
        if (const Result r = session_->home(); !r)
            return fail(r.message(), Stop::Refused);
        stepTimer_.start(stepTimeoutMs_);
        emit homing();
        return; // on when settled again
    }
    const Eigen::Vector3d t = targets_[samples_.size()];
    moving_ = true;
    if (const Result r = session_->moveTo(t.x(), t.y(), t.z(), feedMmPerS_); !r)
        return fail(r.message(), r.kind() == Failure::OutsideWorkspace ? Stop::OutsideWorkspace : Stop::Refused);
    stepTimer_.start(stepTimeoutMs_);
    emit moving(int(samples_.size()), int(targets_.size()));
}

} // namespace delta::device
