// Where a job starts and what must happen first: the robot's reported, homed position (never a made-up one), or,
// when it is not known, that Run homes the robot first (and why). HomeFirst does that homing and says when the
// robot is homed with its position reported, or why not. The window (ui/gcode) and deltactl run both go through
// here; the job check (JobStreamer, the window's Validate) starts from JobStart::checkFromMm and shows its note.
#pragma once

#include "core/profile/robot_profile.h"
#include "core/program/job_check.h"
#include "device/job_failure.h"
#include "device/result.h"

#include <Eigen/Core>

#include <QObject>
#include <QPointer>
#include <QString>

#include <cstdint>
#include <optional>

namespace delta::device {

class RobotSession;

struct JobStart {
    // The robot's reported position, homed; unset while it is not known.
    std::optional<Eigen::Vector3d> positionMm;
    bool homeFirst = false; // Run homes the robot before the job (not homed, or its position is not known)
    QString why;            // why the position is not known: "the robot is not homed"
    // The robot's position is not known, but the job homes it (G28) at this source line before its first move: Run
    // does not home it first (homeFirst false), the job does (0: it does not).
    std::uint64_t jobHomesAtLine = 0;
    // Where the check starts: the reported position, or (homeFirst) where homing puts the effector, the profile's
    // home position; note() then says so.
    Eigen::Vector3d checkFromMm{0, 0, 0};
    // Empty when the check starts from the robot's reported position; else what it started from and why:
    // "start position unknown (the robot is not homed): checked from the home position (0, 0, 295) mm, where Run
    // puts it by homing first".
    QString note() const;
};

// The start of a job on this session now. Not homed (Homed::No or Unknown) or its position not reported: homeFirst,
// unless `job` (read from its start, then rewound) homes the robot before its first move.
JobStart jobStart(const RobotSession& session, JobLines* job = nullptr);

// The source line of the job's G28 when it homes before its first move (G0..G3, a pen move); 0 when it moves first
// or never homes. Reads the lines with core's parser (GcodeParser) up to that step, then rewinds them.
std::uint64_t homesBeforeMoving(JobLines& job, const RobotProfile& profile);

// Homes the robot for a job (G28) and waits for its position report: ready() once it is homed, idle and its
// position known; failed() otherwise (the firmware refused the homing, an alarm, the link dropped).
class HomeFirst : public QObject {
    Q_OBJECT
public:
    explicit HomeFirst(RobotSession* session, QObject* parent = nullptr);
    // Sends G28 (RobotSession::home). A refusal (not connected, busy, in alarm) sends nothing.
    Result start();
    bool running() const { return running_; }

signals:
    void ready();
    void failed(const QString& reason, delta::device::JobFailure kind);

private:
    void finish(const QString& failure, JobFailure kind = JobFailure::Refused);

    QPointer<RobotSession> session_;
    QList<QMetaObject::Connection> conns_;
    QString commandFailure_; // the firmware's refusal of G28, when it came
    bool running_ = false;
};

} // namespace delta::device
