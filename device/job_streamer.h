// JobStreamer: checks a whole G-code job against the workspace before the first byte, then streams it with progress,
// pause/resume/abort and reconnect-safe resumption.
//
// A file is read twice, both times as a stream (never loaded whole): once to validate every move
// along its whole segment (every offending line reported) and to total the path length and the
// time of the motion model, then to send, keeping only the lines handed to the protocol in
// memory. After a link loss the session reopens the link and the protocol resends every line the
// firmware did not confirm; its line numbering makes a repeat harmless, so nothing is lost or
// run twice.
#pragma once

#include "core/program/program.h"
#include "device/job_check.h"
#include "device/job_failure.h"
#include "device/job_source.h"
#include "device/robot_session.h"

#include <QElapsedTimer>
#include <QObject>
#include <QPointer>
#include <QThread>
#include <QTimer>

#include <algorithm>
#include <atomic>
#include <deque>
#include <memory>
#include <optional>

namespace delta::device {

class JobEvents;
class JobWire;

// With a firmware that reports the line it executes (Cap:EXEC_REPORT, and Cap:JOB_LINE_COUNT for
// its numbering), done is what the robot has executed, by its own report (robotReported); else what
// the firmware took into its buffers (its oks).
struct JobProgress {
    quint64 linesDone = 0; // source lines whose commands the firmware finished
    quint64 linesTotal = 0;
    quint64 commandsDone = 0;
    quint64 commandsTotal = 0;
    quint64 lastConfirmedLine = 0; // the last source line the firmware confirmed having
    double pathDoneMm = 0;         // of the commands done
    double pathTotalMm = 0;
    double pathExecutingMm = 0; // the part done of the command the robot executes (robotReported)
    quint64 executingLine = 0;  // the source line the robot executes, by its report (0: none or unknown)
    bool robotReported = false; // the numbers are the robot's own (echo:exec), not the oks
    double elapsedS = 0;
    double etaS = 0; // the robot's time left (JobTime), when etaKnown
    bool etaKnown = false;
    double fraction() const {
        return pathTotalMm > 0 ? std::min(1.0, (pathDoneMm + pathExecutingMm) / pathTotalMm)
                               : (commandsTotal ? double(commandsDone) / double(commandsTotal) : 1.0);
    }
};

class JobStreamer : public QObject {
    Q_OBJECT
public:
    // Pausing: the feed hold is sent and the robot decelerates along its path; Paused: it reported
    // held (RobotSession::motionHeld). resume() goes back to Streaming (or Finishing) once the
    // firmware took the resume.
    enum class State { Idle, Checking, Streaming, Pausing, Paused, Finishing, Done, Failed, Aborted };
    explicit JobStreamer(RobotSession* session, QObject* parent = nullptr);
    ~JobStreamer() override;

    void setModel(const JobModel& model) { model_ = model; }
    // The job's options (its tool mapping, paper height and work offsets: JobModel::cam) for the next check and run.
    const JobModel& model() const { return model_; }
    // The paper height: the robot Z of the file's Z 0 (G54's Z, core/program/cam_lines.h); unset: none.
    void setPaperHeight(std::optional<double> zMm) { model_.cam.paperZMm = zMm; }
    // How many lines the streamer hands to the protocol ahead of what is in flight.
    void setReadAhead(int lines) { readAhead_ = std::max(1, lines); }
    // For the next job: with a tag (1..65535) and a firmware with Cap:JOB_LINE_COUNT, the
    // firmware counts the job's commands that run (M1108 S1 T<tag> before the first, M1108 S0
    // when it ends), the count an exact resume starts from (docs/device.md, Resuming a job).
    void setJobTag(quint16 tag) { jobTag_ = tag; }
    // For the next job: its first `commands` wire commands (arc chords counted one by one) ran
    // already; they are not sent again and count as done.
    void setSkipCommands(quint64 commands) { skipCommands_ = commands; }

    // Validates, then streams. A refusal (state, file, or workspace: the whole check is in
    // lastCheck()) sends nothing.
    Result runFile(const QString& path);
    Result runText(const QByteArray& gcode, const QString& name);
    Result runProgram(const Program& program, const QString& name);
    Result run(std::unique_ptr<JobSource> source);
    // The check alone, as run() would do it now (lastCheck()), nothing sent: the window's check before it homes the
    // robot for the job. Refused while a job runs.
    Result checkText(const QByteArray& gcode, const QString& name);
    // The same, but the check runs on a worker thread and the event loop goes on meanwhile
    // (a file of millions of lines takes seconds): state Checking, checkProgress() as it reads,
    // then started() and streaming, or refused() with the whole check (nothing sent). abort()
    // cancels the check. A refusal of the state or the file comes back at once.
    Result startFile(const QString& path);
    Result start(std::unique_ptr<JobSource> source);

    // pause(): a feed hold in the firmware (refused without Cap:FEED_HOLD): pausing(), then paused()
    // once the robot is at rest. abort(): the firmware's quick stop, out of band in every framing.
    Result pause();
    Result resume();
    Result abort();

    State state() const { return state_; }
    const JobCheck& lastCheck() const { return check_; }
    // The robot's time from source line `fromLine` (`lineDone` of it done, 0..1) to the end of the
    // job, from the check's plan; nullopt when the firmware's limits were not known.
    std::optional<double> remainingS(quint64 fromLine, double lineDone = 0) const;
    const JobProgress& progress() const { return progress_; }
    QString failure() const { return failure_.reason; }
    // What kind of failure ended the job (state() Failed): what a caller decides on (deltactl's exit code).
    JobFailure failureKind() const { return failure_.kind; }

signals:
    void checkProgress(quint64 linesRead);
    void refused(const delta::device::JobCheck& check);
    void started(const delta::device::JobCheck& check);
    void progressed(const delta::device::JobProgress& progress);
    void pausing();
    void paused();
    // The robot holds at a program pause (M0/M1 in source line `line`, after every move before it): `text` is the
    // line's comment (may be empty). resume() goes on.
    void programPaused(quint64 line, const QString& code, const QString& text);
    // A message of the program (M117 in source line `line`), once the robot has done the commands before it.
    void programMessage(quint64 line, const QString& text);
    void resumed();
    void finished(const delta::device::JobProgress& progress);
    void failed(const QString& reason, delta::device::JobFailure kind);
    void aborted(const QString& reason);
    void linkWaiting(const QString& reason);

private:
    // Opens a job file; on failure records the reason as the check's fatal error and returns null.
    std::unique_ptr<JobSource> openFile(const QString& path);
    struct Sent {
        quint64 id = 0;
        quint64 line = 0;
        bool lastOfLine = true; // the last command of its source line
        double pathMm = 0;
    };
    Result canStart() const;
    Eigen::Vector3d checkNow(JobSource& source); // check_ from the session's start (jobStart); returns that start
    JobModel sessionModel() const;               // model_ with the session's machine motion
    Result beginStreaming(std::unique_ptr<JobSource> source, const Eigen::Vector3d& start);
    void resetRun();
    void connectSession();
    void armJob();
    void feed();
    bool feedLine(const std::string& line); // one source line's commands and event; false: stop feeding
    void programPauseReached(quint64 id);
    void emitMessages(bool all = false);
    void onReplied(const CommandReply& reply);
    void finishedEpilogue(const CommandReply& reply);
    void fail(const QString& reason, JobFailure kind = JobFailure::Refused);
    void finishOk();
    void emitProgress();
    void disarmHalt();
    void onExecuted(const ExecReport& report);
    // Abort, alarm: the job ends once the robot reported where it stopped (or after a timeout).
    void endAfterStopReport(bool alarm, const QString& prefix);
    void finishEnd();
    QString stoppedWhere() const;

    QPointer<RobotSession> session_; // the streamer may outlive it (its destructor ends a live job in it)
    JobModel model_;
    int readAhead_ = 32; // more than the protocol's window holds, so that it never runs dry
    std::unique_ptr<JobSource> source_;
    JobCheck check_;
    JobProgress progress_;
    State state_ = State::Idle;
    struct {
        QString reason; // why the job failed or was aborted
        JobFailure kind = JobFailure::Refused;
    } failure_;
    std::deque<Sent> sent_;
    quint64 lineNo_ = 0;
    bool sourceDone_ = false;
    quint64 epilogueId_ = 0;
    bool haltArmed_ = false; // M1107 S1 sent for this job
    bool counting_ = false;  // M1108 S1 sent for this job
    quint16 jobTag_ = 0;
    quint64 skipCommands_ = 0;
    quint64 skip_ = 0; // this job's
    quint64 skipped_ = 0;
    std::unique_ptr<JobEvents> events_; // the program's messages and pauses (M117, M0/M1), the hold's state
    // The robot's own progress (Cap:EXEC_REPORT): each command sent in this run with its number in
    // the firmware's count (M1108), until the robot reported it finished.
    struct Wire {
        quint64 number = 0;
        quint64 line = 0;
        bool lastOfLine = true;
        double pathMm = 0;
        int part = 0, parts = 1; // which of its source line's commands (an arc's chords); 0 parts: M400
    };
    bool robotProgress_ = false;
    quint16 countTag_ = 0;
    std::deque<Wire> wire_;
    quint64 wireNumber_ = 0;
    quint64 reportedLine_ = 0;
    int reportedPerMille_ = -1;
    double executingDone_ = 0; // how much of the executing source line is done (0..1)
    bool ending_ = false;      // waiting for the robot's stop report (endAfterStopReport)
    bool endAlarm_ = false;
    bool endReported_ = false;
    QString endPrefix_;
    QTimer endTimer_;
    QMetaObject::Connection execConn_;
    QElapsedTimer clock_;
    std::unique_ptr<JobWire> jobWire_; // the streaming pass's source lines to wire commands
    QList<QMetaObject::Connection> sessionConns_;
    std::shared_ptr<std::atomic<bool>> cancelCheck_; // the running asynchronous check's cancel flag
    quint64 checkRun_ = 0;                           // which asynchronous check is current
    QThread* checkThread_ = nullptr;                 // the asynchronous check's worker while it runs
};

} // namespace delta::device

Q_DECLARE_METATYPE(delta::device::JobProgress)
