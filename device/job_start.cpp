// Where a job starts (the robot's reported, homed position) and the homing before it.
#include "device/job_start.h"

#include "core/base/number_format.h"
#include "core/program/gcode_parser.h"
#include "core/program/program_validation.h"
#include "device/robot_session.h"

namespace delta::device {

namespace {
QString mm(double v) {
    return QString::fromStdString(formatNumber(v, 2));
}
} // namespace

QString JobStart::note() const {
    if (positionMm)
        return {};
    if (jobHomesAtLine != 0)
        return QStringLiteral("start position unknown (%1): the job homes it in line %2 before it moves")
            .arg(why)
            .arg(jobHomesAtLine);
    return QStringLiteral("start position unknown (%1): checked from the home position (%2, %3, %4) mm, where Run "
                          "puts it by homing first")
        .arg(why, mm(checkFromMm.x()), mm(checkFromMm.y()), mm(checkFromMm.z()));
}

std::uint64_t homesBeforeMoving(JobLines& job, const RobotProfile& profile) {
    GcodeOptions o = gcodeOptionsFor(profile);
    o.keepComments = false;
    o.maxErrors = 1;
    GcodeParser parser(o);
    Program steps;
    std::string line;
    std::uint64_t lineNo = 0, homesAt = 0;
    bool decided = false;
    while (!decided && job.next(line)) {
        ++lineNo;
        parser.feed(line);
        parser.feed("\n");
        parser.drainInto(steps);
        for (const Step& st : steps.steps) {
            if (st.kind == StepKind::Home) {
                homesAt = lineNo;
                decided = true;
                break;
            }
            if (st.isMove()) {
                decided = true;
                break;
            }
        }
    }
    job.rewind();
    return homesAt;
}

JobStart jobStart(const RobotSession& session, JobLines* job) {
    JobStart s;
    const Homed homed = session.homed();
    if (homed == Homed::Yes && session.positionKnown()) {
        const RobotPosition& p = session.position();
        s.positionMm = Eigen::Vector3d(p.xMm, p.yMm, p.zMm);
        s.checkFromMm = *s.positionMm;
        return s;
    }
    s.homeFirst = true;
    if (session.state() == RobotState::Disconnected)
        s.why = QStringLiteral("not connected");
    else if (homed == Homed::No)
        s.why = QStringLiteral("the robot is not homed");
    else if (homed == Homed::Unknown)
        s.why = QStringLiteral("the robot has not reported whether it is homed");
    else
        s.why = QStringLiteral("the robot has not reported its position");
    s.checkFromMm = homePositionMm(session.profile());
    if (job && session.state() != RobotState::Disconnected) {
        s.jobHomesAtLine = homesBeforeMoving(*job, session.profile());
        s.homeFirst = s.jobHomesAtLine == 0;
    }
    return s;
}

HomeFirst::HomeFirst(RobotSession* session, QObject* parent) : QObject(parent), session_(session) {
    qRegisterMetaType<JobFailure>();
}

Result HomeFirst::start() {
    if (running_)
        return Result::failure(QStringLiteral("already homing for the job"), Failure::Refused);
    if (!session_)
        return Result::failure(QStringLiteral("no robot session"), Failure::Refused);
    commandFailure_.clear();
    RobotSession* s = session_;
    conns_ << connect(s, &RobotSession::commandFailed, this,
                      [this](const QString& command, const QString& why, RobotOperation op) {
                          if (op == RobotOperation::Home)
                              commandFailure_ = QStringLiteral("%1: %2").arg(command, why);
                      });
    conns_ << connect(s, &RobotSession::alarmRaised, this, [this](const AlarmInfo& a) {
        finish(QStringLiteral("homing: alarm %1 (%2)").arg(a.code, a.text), JobFailure::Alarm);
    });
    conns_ << connect(s, &RobotSession::disconnected, this, [this](const QString& why) {
        finish(QStringLiteral("homing: link lost: %1").arg(why), JobFailure::LinkLost);
    });
    // Idle after the homing once its position report is in (RobotSession::finishMotion).
    conns_ << connect(s, &RobotSession::stateChanged, this, [this](RobotState st) {
        if (st != RobotState::Idle)
            return;
        if (!commandFailure_.isEmpty())
            finish(QStringLiteral("homing refused: %1").arg(commandFailure_));
        else if (session_->homed() != Homed::Yes || !session_->positionKnown())
            finish(QStringLiteral("homing ended, but the robot did not report a homed position"));
        else
            finish({});
    });
    running_ = true;
    if (Result r = s->home(); !r) {
        running_ = false;
        for (const auto& c : conns_)
            disconnect(c);
        conns_.clear();
        return r;
    }
    return Result::success();
}

void HomeFirst::finish(const QString& failure, JobFailure kind) {
    if (!running_)
        return;
    running_ = false;
    for (const auto& c : conns_)
        disconnect(c);
    conns_.clear();
    if (failure.isEmpty())
        emit ready();
    else
        emit failed(failure, kind);
}

} // namespace delta::device
