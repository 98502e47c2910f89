// What every deltactl device command shares: the session it runs over (Context: connect, fail, and the
// firmware restored at the end), the event-loop wait with a bound (Waiter), the bounds of motion and
// what happens past them (the robot is stopped), the exit codes and how a position is printed.
#pragma once

#include "app/deltactl/cli.h"

#include "device/result.h"
#include "device/robot_session.h"

#include <QEventLoop>
#include <QJsonObject>
#include <QStringList>
#include <QTimer>

#include <memory>

namespace delta::cli {

// Device exit codes (beyond the shared 0..3; documented in docs/device.md and --help).
constexpr int kNoConnection = 4; // the port could not be opened or the firmware did not answer
constexpr int kRefused = 5;      // the robot refused: wrong state, alarm, not homed, firmware error
constexpr int kLinkLost = 6;     // the link dropped during the command

// The options and flags of the device commands, and the help text they share.
extern const QStringList kDeviceValueOptions;
extern const QStringList kDeviceFlags;
extern const QString kDeviceHelp;

// Runs the event loop until `done` is called or the timeout passes (then kFailed with
// `lateMessage`); returns the exit code given.
class Waiter {
public:
    explicit Waiter(int timeoutMs, QString lateMessage = QStringLiteral("timed out")) {
        timer_.setSingleShot(true);
        timer_.setTimerType(Qt::PreciseTimer); // a coarse timer may fire up to 5 % early: never before the bound
        QObject::connect(&timer_, &QTimer::timeout, &loop_, [this, late = std::move(lateMessage)] {
            code_ = kFailed;
            message_ = late;
            timedOut_ = finished_ = true; // what comes after the bound changes neither
            loop_.quit();
        });
        timer_.start(timeoutMs);
    }
    void done(int code, QString message = {}) {
        if (finished_)
            return;
        finished_ = true;
        code_ = code;
        message_ = std::move(message);
        loop_.quit();
    }
    int wait() {
        if (!finished_)
            loop_.exec();
        return code_;
    }
    const QString& message() const { return message_; }
    bool timedOut() const { return timedOut_; }
    // The context of every connection whose lambda refers to this waiter: they go with it.
    QObject* scope() { return &loop_; }

private:
    QEventLoop loop_;
    QTimer timer_;
    int code_ = kOk;
    QString message_;
    bool finished_ = false;
    bool timedOut_ = false;
};

struct Context {
    std::unique_ptr<device::RobotSession> session;
    bool json = false;
    QString command;
    Context() = default;
    Context(const Context&) = delete;
    Context& operator=(const Context&) = delete;
    // Every command leaves the firmware as a plain sender expects it (plain framing, no
    // auto-report, no halt on refusal); a restore that is not confirmed is said on stderr.
    ~Context();
    // Prints why (stderr, or {"ok": false, "error", "exit"} with --json) and returns code.
    int fail(int code, const QString& why) const;
    // Prints the result: `json` with "ok": true under --json, else `text` on stdout; returns kOk.
    int report(QJsonObject json, const QString& text) const;
};

// Parses the shared options, loads the profile and connects. Returns an exit code != kOk on failure.
int open(Context& ctx, const Args& args);

// The longest a motion command may take: twice its planned time (its length over its feed; the
// plan leaves out acceleration and the settle) plus kMotionMarginMs for the lines' round trips.
constexpr int kMotionMarginMs = 10000;
struct MotionBound {
    QString what;    // "the move to (x, y, z) mm"
    int ms = 0;      // the bound
    QString planned; // how it was derived
};
MotionBound plannedMotion(const QString& what, double plannedS);

// Waits for `w`; past its bound a motion still under way (a jog, a homing, a capture, an autotune)
// is stopped (the jog cancel while jogging, else the quick stop) and the message says so. Returns
// kOk or the failure's exit code (printed).
int waitOrStop(Context& ctx, Waiter& w);
// Waits for the session to come back to Idle after a motion command (or to fail), at most bound.ms.
int waitIdle(Context& ctx, const MotionBound& bound);

// The exit code of a command the session refused before sending anything (from Result::kind()).
int refusalExit(const device::Result& r);
// A refusal printed with its exit code; ifOk when r succeeded.
int refusedOr(Context& ctx, const device::Result& r, int ifOk);
// The end of every motion command: a refusal becomes its exit code; otherwise waits for the
// robot to come back to Idle (within the bound) and prints where it is.
int finishMotion(Context& ctx, const device::Result& sent, const MotionBound& bound);

// What the robot reported, and null (JSON) or "unknown" (text) for what it did not.
QJsonObject positionJson(const device::RobotSession& s);
QString positionText(const device::RobotSession& s);
int printPosition(Context& ctx);

// The commands in files of their own.
// --profile robot: reads the connected robot's geometry (M503) and checks motion against it from then on; prints why
// and returns the exit code when the firmware reports none (robot_profile_command.cpp).
int useRobotProfile(Context& ctx, const Args& args);
void registerRobotProfileCommand(Registry& registry);
int runRun(const QStringList& argv); // run_command.cpp
int runPid(const QStringList& argv); // pid_command.cpp

} // namespace delta::cli
