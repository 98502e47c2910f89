// RobotSession: one robot as the program sees it — connection, state machine, typed telemetry, and a command API that
// refuses with a reason.
//
// Everything the UI needs arrives as typed signals and plain structs; nothing outside device/
// parses firmware text.
#pragma once

#include "core/kinematics/kinematics.h"
#include "core/profile/robot_profile.h"
#include "core/program/job_time.h"
#include "device/dialect.h"
#include "device/line_protocol.h"
#include "device/result.h"
#include "device/robot_reports.h"
#include "device/transport.h"

#include <QElapsedTimer>
#include <QObject>
#include <QTimer>

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

namespace delta::device {

// Pausing: a job's feed hold was sent, the robot is still decelerating; Paused: it reported held.
enum class RobotState { Disconnected, Connecting, Idle, Homing, Jogging, Running, Pausing, Paused, Alarm };
const char* robotStateName(RobotState s);

// Whether the robot is homed: Unknown right after connecting to a robot that was already running
// (until its first position report says, or, for a firmware other than ours, until we home it).
enum class Homed { Unknown, No, Yes };

struct AlarmInfo {
    QString code; // LIMIT, FOLLOWING, STALL, HOMING, ESTOP, WATCHDOG
    QString text;
};

struct ColumnGains {
    int column = 0;
    double kp = 0, ki = 0, kd = 0;
    double frictionPwm = 0;
    double feedForward = 0;
};

struct CaptureSample {
    int index = 0;
    qint64 timeUs = 0;
    qint32 setpoint = 0;
    qint32 position = 0;
    qint32 output = 0;
};

// A step-response capture (M1101), parsed and CRC-checked.
struct StepCapture {
    int column = 0;
    int stepCounts = 0;
    double sampleIntervalUs = 0;
    std::vector<CaptureSample> samples;
};

struct AutotuneResult {
    int column = 0;
    double ku = 0, tuS = 0, amplitudeCounts = 0;
    double kp = 0, ki = 0, kd = 0;
    bool applied = false;
};

// One live relay sample of a running autotune (M303 R<ms>, Cap:AUTOTUNE_SAMPLES).
struct AutotuneSample {
    int column = 0;
    double timeS = 0; // since the autotune started, by the firmware's tick clock
    int positionCounts = 0;
    int output = 0; // the relay's duty, ±S
};

// The firmware's job line count (M1108, Cap:JOB_LINE_COUNT): the lines that ran since
// `M1108 S1 T<tag>`, until M1108 S0 or a new session's M110.
struct JobLineCount {
    int tag = 0; // 0: never started since the board's reset
    quint64 lines = 0;
    bool counting = false;
};

// The firmware's executing-line report (Cap:EXEC_REPORT, docs/protocol.md): the job line (M1108's
// count) the robot executes and the part of it done; at a hold, a resume, a stop or an alarm, with
// the event (then: where the robot stopped).
struct ExecReport {
    enum class Event { None, Held, Resumed, Stopped, Alarm };
    int tag = 0;
    quint64 line = 0; // 0: nothing of the job has run
    int perMille = 0; // 0..999 of line `line` done; 1000: it and all before it finished
    Event event = Event::None;
    bool finished() const { return perMille >= 1000; }
};

// Parsers of the firmware's report lines (docs/protocol.md); public so that they are tested alone.
// Our firmware's position report (a Marlin's: device/marlin_replies.h; either: Dialect::parsePosition).
bool parsePosition(const QString& line, RobotPosition& out);
bool parseGains(const QString& line, ColumnGains& out);
// Parses the CAP: lines of one capture (BEGIN, samples, END) and checks the CRC.
Result parseCapture(const QStringList& lines, StepCapture& out);
bool parseAutotune(const QStringList& lines, AutotuneResult& out);
bool parseAutotuneSample(const QString& line, AutotuneSample& out);
bool parseJobLineCount(const QString& line, JobLineCount& out);
bool parseExecReport(const QString& line, ExecReport& out);
// The motion limits and geometry the firmware plans with, from its M503 report (M665 C0..C2 X Y H
// L, M1105 V A J R, M1106 S), with its planner's size; false (and what is missing) when a value is
// not there.
bool parseMachineMotion(const QStringList& m503Lines, int plannerSlots, MachineMotion& out, QString* missing = nullptr);
// A line a console may hide as routine: an ok, the busy keep-alive, a position report (M114, M154), a periodic
// executing-line report (one without an event word; held, resumed, stopped and alarm ones are news).
bool isRoutineReport(const QString& line);

class RobotSession : public QObject {
    Q_OBJECT
public:
    explicit RobotSession(RobotProfile profile, QObject* parent = nullptr);
    ~RobotSession() override;

    // ---- connection ----------------------------------------------------------------------------
    // portId: "sim" (the in-process simulated robot) or a device/pty path. Opens synchronously
    // (a failure names its cause), then handshakes: connected() or connectionFailed().
    Result connectTo(const QString& portId, qint32 baud = 115200);
    // Connects over a transport the caller made (tests, the simulated robot with options).
    Result connectTransport(std::unique_ptr<Transport> transport);
    // Ends the session: restoreFirmwareDefaults() (bounded by restoreTimeoutMs) when the link is up,
    // then closes the port. Returns what the restore reported (success when there was no link).
    Result disconnectFromRobot(int restoreTimeoutMs = 1500);
    // Puts the firmware back as a plain sender (Printrun, socat) expects it: halt on refusal off
    // (M1107 S0), auto-report off (M154 S0), plain framing (M1100 S0, sent last, framed), each
    // only when this session turned it on or the firmware has it. Runs the event loop until the
    // firmware has answered all of them or timeoutMs passed; lines already queued go first.
    // Success says what was restored; a failure says what is unconfirmed (the link stays open).
    Result restoreFirmwareDefaults(int timeoutMs = 1500);
    // After the link drops, try to reopen it every reconnectIntervalMs for reconnectTimeoutMs
    // and resume (numbering kept, unconfirmed lines resent). 0 disables.
    void setAutoReconnect(int timeoutMs, int intervalMs = 250);
    // Protocol options for the next connection (timeouts, window, CRC).
    void setProtocolOptions(const LineProtocol::Options& options) { protocolOptions_ = options; }

    RobotState state() const { return state_; }
    const FirmwareInfo& firmware() const;
    const RobotProfile& profile() const { return kinematics_.profile(); }
    const Kinematics& kinematics() const { return kinematics_; }
    // Checks moves, jogs and jobs against another profile from now on (the connected robot's own: robot_geometry.h).
    void setProfile(const RobotProfile& profile) { kinematics_ = Kinematics(profile); }
    LineProtocol* protocol() const { return protocol_.get(); }
    Transport* transport() const { return transport_.get(); }
    const RobotPosition& position() const { return position_; }
    // The Cartesian position is known: the firmware reported it, homed (for a firmware other than
    // ours: after we homed it). The counts are known once any position report came in.
    bool positionKnown() const { return positionKnown_; }
    bool countsKnown() const { return countsKnown_; }
    const SwitchStates& switches() const { return switches_; }
    // The alarm that stands (state() == Alarm), as the firmware reported it; empty code otherwise.
    const AlarmInfo& alarm() const { return alarm_; }
    // No once the firmware said "not homed" or reset; Yes after a home; Unknown right after
    // connecting to a robot that was already running.
    Homed homed() const { return homed_; }
    // Idle, and nothing sent is waiting for its answer: what a command sent now sees (a position
    // read after a move is in).
    bool settled() const;
    // What the firmware plans motion with (read with M503 when connecting, and again after a
    // command that may change it): set once read; while unset, machineMotionUnknown() says why
    // and a job's time is unknown.
    const std::optional<MachineMotion>& machineMotion() const { return machineMotion_; }
    QString machineMotionUnknown() const { return machineMotionWhy_; }
    bool machineMotionPending() const { return machineMotionPending_; }
    // Which firmware this is (from its M115): what it can do and how its reports read. Unknown while
    // not connected.
    const Dialect& dialect() const { return dialect_; }
    // The firmware's M503 report read right after connecting (and again after M665, M501, M502), every
    // line as the firmware sent it ("echo:  M665 L230.00 R124.00 ..." for a Marlin); unset until its
    // ok came (or when M503 failed). settingsAtConnectRead() says when it is in.
    const std::optional<QStringList>& settingsAtConnect() const { return settingsAtConnect_; }

    // ---- commands: each returns at once; a refusal says why and sends nothing ---------------------
    Result home();
    // A relative move by (dx, dy, dz), then waits for it to finish.
    Result jogBy(double dxMm, double dyMm, double dzMm, double feedMmPerS);
    // Continuous jog: a long move in this direction to the workspace edge, ended by jogStop()
    // (the 0x85 jog-cancel byte). For press-and-hold; never send it on key repeat.
    Result jogStart(double dirX, double dirY, double dirZ, double feedMmPerS);
    Result jogStop();
    // One runner by dMm (M1104; maintenance, allowed before homing).
    Result jogRunner(int column, double dMm, double feedMmPerS);
    Result moveTo(double xMm, double yMm, double zMm, double feedMmPerS);
    Result gripper(double angleDeg);
    // Why an angle is refused for the gripper before anything is sent (Failure::BadArgument); success when fine.
    static Result checkGripperAngle(double angleDeg);
    Result requestPosition();
    Result requestSwitches();
    Result requestGains(int column);
    Result setGains(const ColumnGains& gains);
    Result captureStep(int column, int stepCounts, int durationMs, int decimation = 1);
    Result autotune(int column, int relayPwm, int hysteresisCounts, int cycles, bool apply);
    Result requestSettings();      // M503 → settingsReported
    Result storeSettings();        // M500
    Result loadSettings();         // M501
    Result factoryResetSettings(); // M502
    Result setColumnGeometry(int column, double axisXMm, double axisYMm, double heightMm, double linkMm,
                             double countsPerMm); // M665
    Result clearAlarm();                          // M999
    // Out of band, at once, in any connected state.
    Result emergencyStop(); // M112
    Result quickStop();     // M410
    // A console line as typed (comment stripped); refused while a job runs.
    Result sendRaw(const QString& line);

    // ---- for JobStreamer -------------------------------------------------------------------------
    Result beginJob();
    // Feed hold of a running job (Cap:FEED_HOLD): Pausing at once, Paused when the firmware reports
    // the robot held (motionHeld); resumeJob sends the resume, Running again when it is taken.
    Result pauseJob();
    Result resumeJob();
    void endJob();
    // Asks the firmware for its job line count (M1108); `done` gets it, or an error (no
    // Cap:JOB_LINE_COUNT, refused, link lost).
    Result requestJobLineCount(std::function<void(const JobLineCount&, const QString& error)> done);
    // Sends one line and calls `done` with its reply (0 when refused, see LineProtocol::lastRefusal).
    // runS: its planned run time (LineProtocol::send). A failure is reported as RobotOperation::Job.
    quint64 sendTracked(const QString& command, std::function<void(const CommandReply&)> done = {}, double runS = 0);

    // Why a motion to p (from the current position when known) is refused; empty when it is fine.
    QString workspaceRefusal(const Eigen::Vector3d& target) const;

signals:
    void stateChanged(delta::device::RobotState state);
    void connected(const delta::device::FirmwareInfo& info);
    void connectionFailed(const QString& reason);
    void disconnected(const QString& reason);
    void linkInterrupted(const QString& reason); // the link dropped; reconnecting
    void linkResumed();
    void positionChanged(const delta::device::RobotPosition& position);
    void switchesChanged(const delta::device::SwitchStates& switches);
    void alarmRaised(const delta::device::AlarmInfo& alarm);
    void alarmCleared();
    void gainsReported(const delta::device::ColumnGains& gains);
    void stepCaptured(const delta::device::StepCapture& capture);
    void captureFailed(const QString& reason);
    void autotuneFinished(const delta::device::AutotuneResult& result);
    // Live relay samples while an autotune runs (only from firmware with Cap:AUTOTUNE_SAMPLES).
    void autotuneSampled(const delta::device::AutotuneSample& sample);
    void settingsReported(const QStringList& lines);
    void machineMotionChanged();                              // machineMotion() was read (or found unknown)
    void settingsAtConnectRead(const QStringList& m503Lines); // settingsAtConnect() is in
    // A command failed in the firmware (refused, or the link dropped before it ran); operation: what
    // it was for.
    void commandFailed(const QString& command, const QString& reason, delta::device::RobotOperation operation);
    void consoleLine(bool outgoing, const QString& text);
    void busy(const QString& what);
    void firmwareRestarted();
    void motionHeld();    // the firmware reported the feed hold at rest (echo:hold)
    void motionResumed(); // the firmware took the resume (echo:resumed)
    void executionReported(const delta::device::ExecReport& report); // echo:exec (Cap:EXEC_REPORT)
    void traceReceived(const QString& line); // a trace sample line (M1109, Cap:TRACE): device/trace_recorder reads it

private:
    void setState(RobotState s);
    Result needState(std::initializer_list<RobotState> allowed, const char* what) const;
    Result needIdle(const char* what) const;
    // Refused before sending when this firmware has no command for op (Dialect::lacks).
    Result needFeature(RobotOperation op, const char* what) const;
    void onReady();
    void onReceived(const QString& line);
    void onReplied(const CommandReply& reply);
    void onLinkLost(const QString& reason);
    void tryReconnect();
    void finishMotion(const CommandReply& r, RobotOperation op);
    void forgetRobotState();
    void readMachineMotion();
    void takeMachineMotion(const QStringList& m503Lines);
    QString fmt(double v) const;
    quint64 send(RobotOperation op, const QString& command, std::function<void(const CommandReply&)> done = {},
                 double runS = 0);

    Kinematics kinematics_;
    std::unique_ptr<Transport> transport_;
    std::unique_ptr<LineProtocol> protocol_;
    RobotState state_ = RobotState::Disconnected;
    RobotState stateBeforeAlarm_ = RobotState::Idle;
    RobotPosition position_;
    bool positionKnown_ = false;
    bool countsKnown_ = false;
    Homed homed_ = Homed::Unknown;
    SwitchStates switches_;
    std::optional<MachineMotion> machineMotion_;
    QString machineMotionWhy_ = QStringLiteral("not connected");
    bool machineMotionPending_ = false;
    AlarmInfo alarm_;
    Dialect dialect_;
    std::optional<QStringList> settingsAtConnect_;
    struct Pending {
        RobotOperation op;
        QString command;
        std::function<void(const CommandReply&)> done;
    };
    std::unordered_map<quint64, Pending> pending_;
    LineProtocol::Options protocolOptions_;
    int reconnectTimeoutMs_ = 0;
    int reconnectIntervalMs_ = 250;
    QTimer reconnectTimer_;
    QElapsedTimer reconnectClock_;
    bool resuming_ = false;
    bool lossStreak_ = false; // lost, and no line confirmed since (reconnectClock_ runs from the first loss)
};

} // namespace delta::device

Q_DECLARE_METATYPE(delta::device::RobotPosition)
Q_DECLARE_METATYPE(delta::device::SwitchStates)
Q_DECLARE_METATYPE(delta::device::AlarmInfo)
Q_DECLARE_METATYPE(delta::device::ColumnGains)
Q_DECLARE_METATYPE(delta::device::StepCapture)
Q_DECLARE_METATYPE(delta::device::AutotuneResult)
Q_DECLARE_METATYPE(delta::device::AutotuneSample)
Q_DECLARE_METATYPE(delta::device::FirmwareInfo)
Q_DECLARE_METATYPE(delta::device::RobotState)
Q_DECLARE_METATYPE(delta::device::RobotOperation)
Q_DECLARE_METATYPE(delta::device::ExecReport)
