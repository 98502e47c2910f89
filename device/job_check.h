// The job check (core/program/job_check.h) for the Qt side: its result with QString texts for the window, deltactl
// and the streamer's signals, and validateJob over a JobSource with the wire's command limit.
#pragma once

#include "core/program/job_check.h"
#include "device/job_source.h"

#include <QMetaType>
#include <QString>

#include <functional>
#include <memory>
#include <optional>
#include <vector>

namespace delta::device {

struct JobProblem {
    quint64 line = 0; // 1-based source line (0: the file as a whole)
    QString text;     // the line as read (shortened)
    QString reason;
    QString toString() const; // "line 12: 'G1 X300': (300, 0, 100) is outside the workspace: ..."
};

// The result of the validation pass (JobCheckResult's, with QString texts).
struct JobCheck {
    QString fatal;                    // the job cannot be read at all (missing, binary, ...)
    std::vector<JobProblem> problems; // the first maxProblems offending lines
    quint64 problemCount = 0;         // all of them
    quint64 sourceLines = 0;
    quint64 commands = 0; // lines that go on the wire
    double pathMm = 0;
    // The robot's time for the job (core/program/job_time.h: the firmware's planner with the
    // limits it reported), when estimateKnown; homings G28s are not in it. Unknown (the
    // firmware's limits were not read): estimateUnknown says why.
    double estimatedS = 0;
    bool estimateKnown = false;
    QString estimateUnknown;
    quint64 homings = 0;
    std::shared_ptr<const JobTime> time; // the plan behind estimatedS (remainingS from a line)
    CamReport cam;                       // ignored and mapped codes, pauses, messages, the program end (cam_lines.h)
    QString camText() const;             // JobCheckResult::camText: "ignored: 26× M8, 1× T1 M6", ...
    // Empty when the check started from the robot's reported position; else what it started from and why
    // (device/job_start.h, JobStart::note).
    QString startNote;
    bool ok() const { return fatal.isEmpty() && problemCount == 0; }
    QString text() const; // every stored problem, one a line

    static JobCheck from(const JobCheckResult& result);
};

// The check's robot time for a message: "about 3:20", "about 3:20 plus 1 homing (not
// estimated)", or "time unknown: <why>".
QString jobTimeText(const JobCheck& check);

// What the validation and the time estimate work with.
struct JobModel {
    std::optional<MachineMotion> motion; // the firmware's motion limits (RobotSession::machineMotion)
    QString motionUnknown;               // why they are not known, when not
    std::size_t maxProblems = 200;
    CamOptions cam; // the job's tool mapping, paper height and work offsets (core/program/cam_lines.h)
    // The core check's model, with the longest command a wire line takes (device/frame.h).
    JobCheckModel checkModel() const;
};

// Validates a job in one streaming pass (checkJob). `start` is where the effector is before the job.
// `progress`, when given, is called every kCheckProgressLines source lines with the lines read
// so far; returning false cancels the check (its fatal then says so).
using delta::kCheckProgressLines;
JobCheck validateJob(JobSource& source, const RobotProfile& profile, const Eigen::Vector3d& startMm,
                     const JobModel& model = {}, const std::function<bool(quint64)>& progress = {});

} // namespace delta::device

Q_DECLARE_METATYPE(delta::device::JobCheck)
