// JobStreamer: the check (on a worker thread when asked), then windowed sending with progress, pause/resume/abort.
#include "device/job_streamer.h"

#include "core/portable/protocol.h"
#include "core/program/gcode_writer.h"
#include "core/program/program_validation.h"
#include "device/job_events.h"
#include "device/job_resume.h"
#include "device/job_start.h"
#include "device/job_wire.h"

#include <QPointer>
#include <QThread>
#include <QTimer>

namespace delta::device {

// ---- streaming -----------------------------------------------------------------------------------

JobStreamer::JobStreamer(RobotSession* session, QObject* parent)
    : QObject(parent), session_(session), events_(std::make_unique<JobEvents>()) {
    qRegisterMetaType<JobCheck>();
    qRegisterMetaType<JobProgress>();
    qRegisterMetaType<JobFailure>();
    endTimer_.setSingleShot(true);
    connect(&endTimer_, &QTimer::timeout, this, &JobStreamer::finishEnd);
}

JobStreamer::~JobStreamer() {
    if (cancelCheck_)
        cancelCheck_->store(true);
    if (checkThread_) { // it stops within kCheckProgressLines lines
        checkThread_->wait();
        delete checkThread_;
    }
    // A job still in the session's hands (its replies reach no one now: sendTracked's callbacks hold a guard, not
    // this): stopped, and ended in the session, which would stay Running otherwise. After an abort the quick stop is
    // out already; only its stop report was awaited.
    const bool live =
        state_ == State::Streaming || state_ == State::Pausing || state_ == State::Paused || state_ == State::Finishing;
    if (!session_ || !(live || ending_))
        return;
    for (const auto& c : sessionConns_)
        disconnect(c);
    if (live)
        session_->quickStop();
    disarmHalt();
    session_->endJob();
}

std::unique_ptr<JobSource> JobStreamer::openFile(const QString& path) {
    QString error;
    auto source = JobSource::fromFile(path, &error);
    if (!source) {
        check_ = JobCheck{};
        check_.fatal = error;
    }
    return source;
}

Result JobStreamer::runFile(const QString& path) {
    auto source = openFile(path);
    if (!source)
        return Result::failure(check_.fatal);
    return run(std::move(source));
}

Result JobStreamer::runText(const QByteArray& gcode, const QString& name) {
    return run(JobSource::fromText(gcode, name));
}

Result JobStreamer::runProgram(const Program& program, const QString& name) {
    GcodeWriteOptions o;
    o.header = true;
    return run(JobSource::fromText(QByteArray::fromStdString(toGcode(program, o)), name));
}

namespace {
QString refusalText(const JobCheck& check, const QString& name) {
    if (!check.fatal.isEmpty())
        return check.fatal;
    QString t = QStringLiteral("%1: %2 line(s) refused before sending:\n%3")
                    .arg(name)
                    .arg(check.problemCount)
                    .arg(check.text());
    if (!check.startNote.isEmpty())
        t += QStringLiteral("\n(%1)").arg(check.startNote);
    return t;
}

} // namespace

JobModel JobStreamer::sessionModel() const {
    JobModel m = model_;
    m.motion = session_->machineMotion();
    m.motionUnknown = session_->machineMotionUnknown();
    return m;
}

Result JobStreamer::canStart() const {
    if (state_ == State::Streaming || state_ == State::Pausing || state_ == State::Paused ||
        state_ == State::Finishing || state_ == State::Checking)
        return Result::failure(QStringLiteral("a job is already running"));
    if (session_->state() != RobotState::Idle)
        return Result::failure(QStringLiteral("cannot start a job: the robot is %1")
                                   .arg(QLatin1String(robotStateName(session_->state()))));
    return Result::success();
}

Eigen::Vector3d JobStreamer::checkNow(JobSource& source) {
    const JobStart from = jobStart(*session_, &source);
    check_ = validateJob(source, session_->profile(), from.checkFromMm, sessionModel());
    check_.startNote = from.note();
    return from.checkFromMm;
}

Result JobStreamer::checkText(const QByteArray& gcode, const QString& name) {
    if (state_ == State::Streaming || state_ == State::Pausing || state_ == State::Paused ||
        state_ == State::Finishing || state_ == State::Checking)
        return Result::failure(QStringLiteral("a job is already running")); // its check stays the last one
    const std::unique_ptr<JobSource> source = JobSource::fromText(gcode, name);
    checkNow(*source);
    return check_.ok() ? Result::success() : Result::failure(refusalText(check_, source->displayName()));
}

Result JobStreamer::run(std::unique_ptr<JobSource> source) {
    if (Result r = canStart(); !r)
        return r;
    state_ = State::Checking;
    const Eigen::Vector3d start = checkNow(*source);
    if (!check_.ok()) {
        state_ = State::Idle;
        return Result::failure(refusalText(check_, source->displayName()));
    }
    return beginStreaming(std::move(source), start);
}

Result JobStreamer::startFile(const QString& path) {
    auto source = openFile(path);
    if (!source)
        return Result::failure(check_.fatal);
    return start(std::move(source));
}

Result JobStreamer::start(std::unique_ptr<JobSource> source) {
    if (Result r = canStart(); !r)
        return r;
    const JobStart jobFrom = jobStart(*session_, source.get());
    const Eigen::Vector3d from = jobFrom.checkFromMm;
    state_ = State::Checking;
    check_ = JobCheck{};
    // The worker thread owns the source and writes only `result` and `linesRead`; this thread
    // reads them once the thread has finished (and the progress counter, atomically, meanwhile).
    auto cancel = std::make_shared<std::atomic<bool>>(false);
    auto linesRead = std::make_shared<std::atomic<quint64>>(0);
    auto result = std::make_shared<JobCheck>();
    std::shared_ptr<JobSource> src(std::move(source));
    cancelCheck_ = cancel;
    const quint64 runId = ++checkRun_;
    QThread* thread =
        QThread::create([cancel, linesRead, result, src, profile = session_->profile(), model = sessionModel(), from] {
            *result = validateJob(*src, profile, from, model, [&](quint64 lines) {
                linesRead->store(lines);
                return !cancel->load();
            });
        });
    auto* poll = new QTimer(this);
    connect(poll, &QTimer::timeout, this, [this, runId, linesRead, last = quint64(0)]() mutable {
        const quint64 n = linesRead->load();
        if (checkRun_ == runId && n != last) {
            last = n;
            emit checkProgress(n);
        }
    });
    poll->start(50);
    connect(thread, &QThread::finished, this, [this, thread, poll, runId, result, src, from, note = jobFrom.note()] {
        poll->deleteLater();
        thread->deleteLater();
        if (checkThread_ == thread)
            checkThread_ = nullptr;
        if (checkRun_ != runId || state_ != State::Checking)
            return; // aborted meanwhile
        cancelCheck_.reset();
        check_ = std::move(*result);
        check_.startNote = note;
        if (check_.ok() && session_->state() != RobotState::Idle)
            check_.fatal = QStringLiteral("cannot start a job: the robot is %1")
                               .arg(QLatin1String(robotStateName(session_->state())));
        if (!check_.ok()) {
            state_ = State::Idle;
            emit refused(check_);
            return;
        }
        if (Result r = beginStreaming(JobSource::shared(src), from); !r) {
            check_.fatal = r.message();
            emit refused(check_);
        }
    });
    checkThread_ = thread;
    thread->start();
    return Result::success();
}

Result JobStreamer::beginStreaming(std::unique_ptr<JobSource> source, const Eigen::Vector3d& start) {
    if (!source->rewind()) {
        state_ = State::Idle;
        return Result::failure(QStringLiteral("%1: cannot read it a second time").arg(source->displayName()));
    }
    if (Result r = session_->beginJob(); !r) {
        state_ = State::Idle;
        return r;
    }
    source_ = std::move(source);
    jobWire_ = std::make_unique<JobWire>(session_->profile(), start, model_.checkModel(), check_.time);
    resetRun();
    connectSession();
    state_ = State::Streaming;
    armJob();
    emit started(check_);
    feed();
    return Result::success();
}

// A new run's progress and counters, from the check.
void JobStreamer::resetRun() {
    progress_ = JobProgress{};
    events_->reset();
    progress_.linesTotal = check_.sourceLines;
    progress_.commandsTotal = check_.commands;
    progress_.pathTotalMm = check_.pathMm;
    progress_.etaS = check_.estimatedS;
    progress_.etaKnown = check_.estimateKnown;
    failure_ = {};
    sent_.clear();
    lineNo_ = 0;
    sourceDone_ = false;
    epilogueId_ = 0;
    wire_.clear();
    wireNumber_ = 0;
    reportedLine_ = 0;
    reportedPerMille_ = -1;
    executingDone_ = 0;
    ending_ = false;
    endReported_ = false;
    endTimer_.stop();
    clock_.start();
}

// What the session reports while the job runs: alarms, link waits, the hold and resume, a disconnect.
void JobStreamer::connectSession() {
    for (const auto& c : sessionConns_)
        disconnect(c);
    sessionConns_.clear();
    sessionConns_ << connect(session_, &RobotSession::alarmRaised, this, [this](const AlarmInfo& a) {
        if (robotProgress_)
            endAfterStopReport(true, QStringLiteral("alarm %1 (%2)").arg(a.code, a.text));
        else
            fail(QStringLiteral("alarm %1 (%2) after source line %3").arg(a.code, a.text).arg(progress_.linesDone),
                 JobFailure::Alarm);
    });
    sessionConns_ << connect(session_, &RobotSession::linkInterrupted, this, [this](const QString& why) {
        emit linkWaiting(
            QStringLiteral("%1; waiting to resume after source line %2").arg(why).arg(progress_.linesDone));
    });
    sessionConns_ << connect(session_, &RobotSession::motionHeld, this, [this] {
        if (state_ != State::Pausing)
            return;
        state_ = State::Paused;
        emit paused();
        if (const auto& p = events_->held())
            emit programPaused(p->line, p->code, p->text);
    });
    sessionConns_ << connect(session_, &RobotSession::motionResumed, this, [this] {
        if ((state_ != State::Pausing && state_ != State::Paused) || !events_->resumeSent)
            return;
        events_->resumeSent = false;
        events_->resumed();
        state_ = events_->holdFromFinishing ? State::Finishing : State::Streaming;
        emit resumed();
        feed();
    });
    sessionConns_ << connect(session_, &RobotSession::disconnected, this, [this](const QString& why) {
        fail(QStringLiteral("link lost: %1; the firmware finished through source line %2")
                 .arg(why)
                 .arg(progress_.linesDone),
             JobFailure::LinkLost);
    });
}

// The job's modes in the firmware (M1107 S1: halt on a refusal; M1108 S1: count the job's commands, which the
// robot's progress reports number) and what a resume skips.
void JobStreamer::armJob() {
    // Lines already sent after one the firmware refuses must not run: the firmware skips them
    // (M1107 S1) until the job ends (M1107 S0).
    haltArmed_ = session_->firmware().haltOnRefusal;
    if (haltArmed_)
        session_->sendTracked(QStringLiteral(DELTA_PROTOCOL_M_HALT_ON_REFUSAL " S1"));
    // After M1107 S1, so that the count is the job's commands alone. A firmware that reports the
    // line it executes numbers it in this count: then the progress is the robot's (a tag of our
    // own when the caller gave none).
    robotProgress_ = session_->firmware().jobLineCount && session_->firmware().execReport;
    if (robotProgress_ && jobTag_ == 0)
        jobTag_ = JobResumeStore::newTag();
    progress_.robotReported = robotProgress_;
    countTag_ = jobTag_;
    disconnect(execConn_);
    if (robotProgress_)
        execConn_ = connect(session_, &RobotSession::executionReported, this, &JobStreamer::onExecuted);
    counting_ = jobTag_ != 0 && session_->firmware().jobLineCount;
    if (counting_)
        session_->sendTracked(QStringLiteral(DELTA_PROTOCOL_M_JOB_LINE_COUNT " S1 T%1").arg(jobTag_));
    jobTag_ = 0; // both for one job
    skip_ = skipCommands_;
    skipCommands_ = 0;
    skipped_ = 0;
}

void JobStreamer::disarmHalt() {
    if (counting_) { // first: the lines after it are no job's
        counting_ = false;
        if (session_->protocol() && session_->protocol()->state() == LineProtocol::State::Ready)
            session_->sendTracked(QStringLiteral(DELTA_PROTOCOL_M_JOB_LINE_COUNT " S0"));
    }
    if (!haltArmed_)
        return;
    haltArmed_ = false;
    if (session_->protocol() && session_->protocol()->state() == LineProtocol::State::Ready)
        session_->sendTracked(QStringLiteral(DELTA_PROTOCOL_M_HALT_ON_REFUSAL " S0"));
}

void JobStreamer::feed() {
    if (state_ != State::Streaming || ending_ || events_->stopped())
        return;
    LineProtocol* proto = session_->protocol();
    std::string line;
    while (!sourceDone_ && proto->queuedCount() < readAhead_) {
        if (!source_->next(line)) {
            sourceDone_ = true;
            break;
        }
        ++lineNo_;
        if (!feedLine(line))
            return;
    }
    if (sourceDone_ && sent_.empty() && epilogueId_ == 0) {
        // Every line is in the firmware: wait until the moves are done.
        state_ = State::Finishing;
        epilogueId_ =
            session_->sendTracked(QStringLiteral("M400"), [self = QPointer<JobStreamer>(this)](const CommandReply& r) {
                if (self)
                    self->finishedEpilogue(r);
            });
        if (robotProgress_ && epilogueId_ != 0) // counted too: the robot's last report may name it
            wire_.push_back(Wire{++wireNumber_, lineNo_, true, 0, 0, 0}); // no part of the last line's time
    }
}

// Source line lineNo_: its commands sent (or skipped as done on a resume), then its event: a message queued, the
// feeding stopped at a program pause or at the program end. False: stop feeding now.
bool JobStreamer::feedLine(const std::string& line) {
    const WireLine wl = jobWire_->line(line, lineNo_);
    quint64 lastId = 0;
    for (std::size_t k = 0; k < wl.commands.size(); ++k) {
        const WireCommand& c = wl.commands[k];
        Sent s;
        s.line = lineNo_;
        s.lastOfLine = c.lastOfLine;
        s.pathMm = c.pathMm;
        events_->fed();
        if (skipped_ < skip_) { // ran before a resume: done, not sent again
            ++skipped_;
            ++progress_.commandsDone;
            progress_.linesDone = s.lastOfLine ? s.line : s.line - 1;
            progress_.lastConfirmedLine = s.line;
            progress_.pathDoneMm += s.pathMm;
            continue;
        }
        s.id = session_->sendTracked(
            QString::fromStdString(c.text),
            [self = QPointer<JobStreamer>(this)](const CommandReply& r) {
                if (self)
                    self->onReplied(r);
            },
            c.runS);
        if (s.id == 0) {
            fail(QStringLiteral("line %1: cannot send: %2").arg(lineNo_).arg(session_->protocol()->lastRefusal()));
            return false;
        }
        lastId = s.id;
        sent_.push_back(s);
        if (robotProgress_)
            wire_.push_back(Wire{++wireNumber_, s.line, s.lastOfLine, s.pathMm, int(k), int(wl.commands.size())});
    }
    switch (wl.event.kind) {
    case CamEvent::Kind::None:
        return true;
    case CamEvent::Kind::Message:
        events_->addMessage(lineNo_, QString::fromStdString(wl.event.text));
        emitMessages();
        return true;
    case CamEvent::Kind::Pause:
        if (lastId == 0) // its M400 ran before a resume: the pause is behind the robot
            return true;
        events_->stopAt(lastId,
                        {lineNo_, QString::fromStdString(wl.event.code), QString::fromStdString(wl.event.text)});
        return false;
    case CamEvent::Kind::End:
        sourceDone_ = true; // nothing after it is read or sent
        return true;
    }
    return true;
}

// The pause's M400 came back: the robot finished every move before it; the feed hold holds it there.
void JobStreamer::programPauseReached(quint64 id) {
    const std::optional<JobEvents::Pause> p = events_->reached(id);
    if (p && state_ == State::Paused) // a user's hold came first and holds the robot already
        emit programPaused(p->line, p->code, p->text);
    if (!p || state_ != State::Streaming)
        return; // held or holding (a user's hold came first: motionHeld shows the pause)
    if (Result r = pause(); !r)
        fail(QStringLiteral("line %1: %2: cannot hold the robot for the program's pause: %3")
                 .arg(p->line)
                 .arg(p->code, r.message()));
}

void JobStreamer::emitMessages(bool all) {
    for (const JobEvents::Message& m : events_->due(progress_.commandsDone, all))
        emit programMessage(m.line, m.text);
}

// M400's reply after the last line: the robot finished every move (or could not).
void JobStreamer::finishedEpilogue(const CommandReply& r) {
    if (ending_)
        return;
    if (state_ != State::Finishing &&
        !(events_->holdFromFinishing && (state_ == State::Pausing || state_ == State::Paused)))
        return;
    if (state_ != State::Finishing) // held with nothing left to run: let the firmware go on
        session_->resumeJob();
    if (r.accepted)
        finishOk();
    else
        fail(QStringLiteral("waiting for the last moves: %1").arg(r.error));
}

void JobStreamer::onReplied(const CommandReply& reply) {
    if (sent_.empty() || sent_.front().id != reply.id)
        return;
    const Sent s = sent_.front();
    sent_.pop_front();
    if (ending_)
        return; // an alarm or an abort: the job ends with the robot's stop report (finishEnd)
    if (state_ == State::Aborted) {
        if (sent_.empty())
            emitProgress();
        return;
    }
    if (state_ != State::Streaming && state_ != State::Pausing && state_ != State::Paused)
        return;
    if (!reply.accepted) {
        if (reply.error == QLatin1String("firmware restarted"))
            fail(QStringLiteral("the firmware restarted during the job: it had finished through source line %1; "
                                "home it and run the job again from line %2")
                     .arg(progress_.linesDone)
                     .arg(progress_.linesDone + 1),
                 JobFailure::FirmwareRestarted);
        else
            fail(QStringLiteral("line %1: the firmware refused it: %2").arg(s.line).arg(reply.error));
        return;
    }
    progress_.lastConfirmedLine = s.line;
    programPauseReached(s.id);
    if (robotProgress_) { // done is what the robot reports executed (onExecuted), not what it took
        feed();
        return;
    }
    ++progress_.commandsDone;
    // A line sent as several commands (an arc's chords) is done with its last one.
    progress_.linesDone = s.lastOfLine ? s.line : s.line - 1;
    progress_.pathDoneMm += s.pathMm;
    emitProgress();
    feed();
}

// The robot's report of the line it executes (Cap:EXEC_REPORT): the commands before it are done,
// and the part of it reported. Never backwards (a report behind the last changes nothing).
void JobStreamer::onExecuted(const ExecReport& r) {
    if (!robotProgress_ || r.tag != countTag_ || endReported_)
        return;
    const bool live = state_ == State::Streaming || state_ == State::Pausing || state_ == State::Paused ||
                      state_ == State::Finishing || ending_;
    if (!live)
        return;
    const bool ahead = r.line > reportedLine_ || (r.line == reportedLine_ && r.perMille >= reportedPerMille_);
    if (ahead) {
        reportedLine_ = r.line;
        reportedPerMille_ = r.perMille;
        while (!wire_.empty() && (wire_.front().number < r.line || (wire_.front().number == r.line && r.finished()))) {
            const Wire& w = wire_.front();
            ++progress_.commandsDone;
            progress_.linesDone = w.lastOfLine ? w.line : w.line - 1;
            progress_.pathDoneMm += w.pathMm;
            wire_.pop_front();
        }
        progress_.pathExecutingMm = 0;
        executingDone_ = 0;
        progress_.executingLine = 0;
        if (!wire_.empty() && wire_.front().number == r.line) {
            const Wire& w = wire_.front();
            const double part = r.perMille / 1000.0;
            progress_.pathExecutingMm = w.pathMm * part;
            // An arc's chords share their line; the closing M400 (parts 0) comes after all of it.
            executingDone_ = w.parts > 0 ? (w.part + part) / w.parts : 1.0;
            progress_.executingLine = w.line;
        }
    }
    if (ending_ && (r.event == ExecReport::Event::Stopped || r.event == ExecReport::Event::Alarm)) {
        endReported_ = true;
        emitProgress();
        finishEnd();
        return;
    }
    emitProgress();
}

// Where the robot stopped, by its last report.
QString JobStreamer::stoppedWhere() const {
    if (reportedPerMille_ < 0)
        return QStringLiteral("the robot did not report where it stopped (done through source line %1 by the last "
                              "word from it)")
            .arg(progress_.linesDone);
    if (progress_.executingLine != 0)
        return QStringLiteral("the robot stopped in source line %1 (%2 % of it done)")
            .arg(progress_.executingLine)
            .arg(reportedPerMille_ / 10.0, 0, 'f', 1);
    if (progress_.linesDone == 0)
        return QStringLiteral("the robot stopped before it ran any line of the job");
    return QStringLiteral("the robot stopped after source line %1").arg(progress_.linesDone);
}

void JobStreamer::endAfterStopReport(bool alarm, const QString& prefix) {
    if (ending_)
        return;
    ending_ = true;
    endAlarm_ = alarm;
    if (alarm && session_->protocol())
        session_->protocol()->dropQueued(); // the firmware refuses them now
    endPrefix_ = prefix;
    endTimer_.start(3000);
}

void JobStreamer::finishEnd() {
    if (!ending_)
        return;
    endTimer_.stop();
    ending_ = false;
    endReported_ = true;
    const QString why = QStringLiteral("%1: %2").arg(endPrefix_, stoppedWhere());
    if (endAlarm_) {
        fail(why, JobFailure::Alarm);
        return;
    }
    disarmHalt();
    session_->endJob();
    source_.reset();
    failure_.reason = why;
    emit aborted(why);
}

void JobStreamer::emitProgress() {
    progress_.elapsedS = clock_.isValid() ? clock_.elapsed() / 1000.0 : 0;
    if (!robotProgress_ && sourceDone_ && sent_.empty())
        progress_.linesDone = progress_.linesTotal;
    // The robot's time from where it is by its own report (the line it executes and how far), or
    // else from the first line the firmware has not confirmed (its planner and command buffer may
    // still hold earlier ones).
    const std::optional<double> left = progress_.executingLine != 0
                                           ? remainingS(progress_.executingLine, executingDone_)
                                           : remainingS(progress_.linesDone + 1);
    progress_.etaKnown = left.has_value();
    progress_.etaS = left.value_or(0);
    emit progressed(progress_);
    emitMessages();
}

std::optional<double> JobStreamer::remainingS(quint64 fromLine, double lineDone) const {
    if (!check_.time)
        return std::nullopt;
    return check_.time->remainingS(fromLine, lineDone);
}

void JobStreamer::finishOk() {
    state_ = State::Done;
    // M400's ok: the robot finished every move.
    progress_.linesDone = progress_.linesTotal;
    progress_.commandsDone = progress_.commandsTotal;
    progress_.pathDoneMm = progress_.pathTotalMm;
    progress_.pathExecutingMm = 0;
    progress_.executingLine = 0;
    executingDone_ = 0;
    wire_.clear();
    emitProgress();
    emitMessages(true);
    for (const auto& c : sessionConns_)
        disconnect(c);
    disarmHalt();
    session_->endJob();
    source_.reset();
    emit finished(progress_);
}

void JobStreamer::fail(const QString& reason, JobFailure kind) {
    if (state_ == State::Failed || state_ == State::Done || state_ == State::Aborted)
        return;
    state_ = State::Failed;
    failure_ = {reason, kind};
    ending_ = false;
    endTimer_.stop();
    for (const auto& c : sessionConns_)
        disconnect(c);
    if (session_->protocol())
        session_->protocol()->dropQueued();
    disarmHalt();
    session_->endJob();
    source_.reset();
    emit failed(reason, kind);
}

Result JobStreamer::pause() {
    if (state_ != State::Streaming && state_ != State::Finishing)
        return Result::failure(QStringLiteral("cannot pause: no job is streaming"));
    if (Result r = session_->pauseJob(); !r)
        return r;
    events_->holdFromFinishing = state_ == State::Finishing;
    events_->resumeSent = false;
    state_ = State::Pausing;
    emit pausing();
    return Result::success();
}

Result JobStreamer::resume() {
    if (state_ != State::Pausing && state_ != State::Paused)
        return Result::failure(QStringLiteral("cannot resume: no job is paused"));
    if (Result r = session_->resumeJob(); !r)
        return r;
    events_->resumeSent = true; // Streaming again when the firmware reports it took the resume
    return Result::success();
}

Result JobStreamer::abort() {
    if (state_ == State::Checking && cancelCheck_) { // an asynchronous check: nothing was sent
        cancelCheck_->store(true);
        cancelCheck_.reset();
        ++checkRun_;
        state_ = State::Aborted;
        failure_.reason = QStringLiteral("aborted while checking the job");
        emit aborted(failure_.reason);
        return Result::success();
    }
    if (state_ != State::Streaming && state_ != State::Pausing && state_ != State::Paused && state_ != State::Finishing)
        return Result::failure(QStringLiteral("cannot abort: no job is running"));
    state_ = State::Aborted;
    for (const auto& c : sessionConns_)
        disconnect(c);
    session_->quickStop();
    if (robotProgress_) { // aborted() names the line once the robot reported where it stopped
        endAfterStopReport(false, QStringLiteral("aborted"));
        return Result::success();
    }
    disarmHalt();
    session_->endJob();
    source_.reset();
    const QString why = QStringLiteral("aborted after source line %1").arg(progress_.linesDone);
    failure_.reason = why;
    emit aborted(why);
    return Result::success();
}

} // namespace delta::device
