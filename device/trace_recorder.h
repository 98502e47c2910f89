// TraceRecorder: the firmware's trace (M1109, Cap:TRACE) of one session recorded — started and stopped,
// each sample line read, its sequence number unwrapped into its time, the lost samples counted, and the
// measured counts turned into the effector's position by the forward kinematics of the session's profile.
//
// A sample's position is known only when the session knows the robot homed as the sample arrives (the
// firmware sends the samples and the oks in order, so a sample taken during a homing arrives before
// the homing's ok); otherwise it stays unknown (never 0). Lost samples are counted, never filled in.
#pragma once

#include "core/analysis/trace_csv.h"
#include "core/analysis/trace_stream.h"
#include "device/result.h"

#include <QObject>
#include <QString>

#include <functional>
#include <vector>

namespace delta::device {

class RobotSession;
struct FirmwareInfo;

class TraceRecorder : public QObject {
    Q_OBJECT
public:
    explicit TraceRecorder(RobotSession* session, QObject* parent = nullptr);

    // Whether the firmware offers the trace (Cap:TRACE in its M115).
    static bool supported(const FirmwareInfo& info);
    // The most samples per second any firmware takes (M1109 S1..kTraceMaxHz).
    static int maxHz();
    // The most this firmware takes: its Cap:TRACE_MAX_HZ (the Mega's is lower), else maxHz().
    static int maxHz(const FirmwareInfo& info);
    // The rate to trace at when the user chose none: `preferred`, or this firmware's highest if lower.
    static int defaultHz(const FirmwareInfo& info, int preferred);

    // Sends `M1109 S<hz>` (the rows of a trace before are dropped); `done` gets "" once the firmware
    // answered with its period, else why it failed. Refused, nothing sent: no link, no Cap:TRACE, hz
    // outside 1..maxHz(firmware), a trace already running.
    Result start(int hz, std::function<void(const QString& error)> done = {});
    // Sends `M1109 S0`; `done` gets "" once its ok came (every sample taken before is in), else why not.
    Result stop(std::function<void(const QString& error)> done = {});

    bool running() const { return running_; }
    // The firmware's sample period [ms] (its echo:M1109 P); 0 before it answered.
    double periodMs() const { return periodMs_; }
    // Every sample received, in order (t_s from its index and the period).
    const std::vector<TraceRow>& rows() const { return rows_; }
    const TraceSequence& sequence() const { return sequence_; }
    // Samples received while the robot was not homed, or where the links cannot meet: position unknown.
    std::size_t unknownPositions() const { return unknown_; }
    // Lines with the trace prefix that are not sample lines, and the first of them with why.
    std::size_t malformed() const { return malformed_; }
    const QString& firstMalformed() const { return firstMalformed_; }
    // One line for a person: "1234 samples at 5 ms, 3 lost in 2 gaps (largest 2), 0 malformed".
    QString summary() const;

    // A sample line as it came from the firmware (RobotSession::traceReceived); public for tests.
    void take(const QString& line);

signals:
    void sampled(const delta::TraceRow& row);

private:
    RobotSession* session_;
    bool running_ = false;
    double periodMs_ = 0;
    std::vector<TraceRow> rows_;
    std::vector<std::uint64_t> index_; // each row's sample index k (its time once the period is known)
    TraceSequence sequence_;
    std::size_t unknown_ = 0;
    std::size_t malformed_ = 0;
    QString firstMalformed_;
};

} // namespace delta::device
