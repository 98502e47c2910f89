// The job check's result in QString texts, and validateJob over a JobSource.
#include "device/job_check.h"

#include "core/base/number_format.h"
#include "device/frame.h"

#include <QStringList>

namespace delta::device {

QString JobProblem::toString() const {
    if (line == 0)
        return reason;
    return text.isEmpty() ? QStringLiteral("line %1: %2").arg(line).arg(reason)
                          : QStringLiteral("line %1: '%2': %3").arg(line).arg(text, reason);
}

QString JobCheck::text() const {
    QStringList out;
    if (!fatal.isEmpty())
        out << fatal;
    for (const JobProblem& p : problems)
        out << p.toString();
    if (problemCount > problems.size())
        out << QStringLiteral("... and %1 more").arg(problemCount - problems.size());
    return out.join(QLatin1Char('\n'));
}

JobCheck JobCheck::from(const JobCheckResult& r) {
    JobCheck c;
    c.fatal = QString::fromStdString(r.fatal);
    c.problems.reserve(r.problems.size());
    for (const JobLineProblem& p : r.problems)
        c.problems.push_back({p.line, QString::fromStdString(p.text), QString::fromStdString(p.reason)});
    c.problemCount = r.problemCount;
    c.sourceLines = r.sourceLines;
    c.commands = r.commands;
    c.pathMm = r.pathMm;
    c.estimatedS = r.estimatedS;
    c.estimateKnown = r.estimateKnown;
    c.estimateUnknown = QString::fromStdString(r.estimateUnknown);
    c.homings = r.homings;
    c.time = r.time;
    c.cam = r.cam;
    return c;
}

QString JobCheck::camText() const {
    JobCheckResult r;
    r.cam = cam;
    return QString::fromStdString(r.camText());
}

QString jobTimeText(const JobCheck& check) {
    JobCheckResult r;
    r.estimatedS = check.estimatedS;
    r.estimateKnown = check.estimateKnown;
    r.estimateUnknown = check.estimateUnknown.toStdString();
    r.homings = check.homings;
    return QString::fromStdString(delta::jobTimeText(r));
}

JobCheckModel JobModel::checkModel() const {
    JobCheckModel m;
    m.motion = motion;
    m.motionUnknown = motionUnknown.toStdString();
    m.maxProblems = maxProblems;
    m.maxCommandBytes = kMaxCommandBytes;
    m.cam = cam;
    return m;
}

JobCheck validateJob(JobSource& source, const RobotProfile& profile, const Eigen::Vector3d& startMm,
                     const JobModel& model, const std::function<bool(quint64)>& progress) {
    std::function<bool(std::uint64_t)> tick;
    if (progress)
        tick = [&progress](std::uint64_t lines) { return progress(quint64(lines)); };
    return JobCheck::from(checkJob(source, profile, startMm, model.checkModel(), tick));
}

} // namespace delta::device
