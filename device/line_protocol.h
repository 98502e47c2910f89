// LineProtocol: the host side of docs/protocol.md over a Transport — handshake, numbering, Resend,
// windowed streaming from ADVANCED_OK, CRC framing, busy-aware timeouts, emergency bytes.
//
// Lines handed to send() are queued, numbered when they go out, and kept until the firmware has
// them (its `ok N<n>` names the last line its framer accepted, a `Resend: r` says it has r−1), so
// a Resend, a timeout or a reconnect can send them again; the firmware's numbering check makes a
// repeated line harmless. A line is finished (replied()) when its own `ok` comes, which the
// firmware sends when the line has executed: with N and B, the line an ok belongs to is
// N − (capacity − B), capacity being the command buffer size (the largest B seen). Lines stay in
// flight by bytes: with a firmware that reports its receive buffer (Cap:RX_BUFFER), up to half of
// it unconfirmed (byteBudget()), however many lines that is (at most maxWindow); with a firmware that
// reports only Cap:ADVANCED_OK, `capacity` lines; with a stock Marlin whose oks carry N, P and B (its
// ADVANCED_OK, which its M115 never names), its command buffer's size, `capacity` + 1; with neither, one.
// A Marlin's ok N<n> names the line it is for (Dialect::okNamesItsOwnLine): that line is done, and the
// firmware holds the capacity − B lines after it.
#pragma once

#include "device/dialect.h"
#include "device/frame.h"
#include "device/transport.h"

#include <QElapsedTimer>
#include <QObject>
#include <QStringList>
#include <QTimer>

#include <cstdint>
#include <deque>
#include <string>

namespace delta::device {

// What the firmware said about itself (banner and M115).
struct FirmwareInfo {
    QString firmwareName;    // the FIRMWARE_NAME value, e.g. "DeltaStudio 0.1.0 (board:host)"
    QString banner;          // the echo: banner line after "start", when seen
    QString protocolVersion; // PROTOCOL_VERSION as the firmware wrote it ("1", Marlin's "1.0"; empty when not reported)
    bool advancedOk = false;
    bool emergencyParser = false;
    bool autoreportPos = false;
    bool jogCancelByte = false;
    bool crc16 = false;
    bool stepCapture = false;
    bool autotune = false;
    bool haltOnRefusal = false;   // Cap:HALT_ON_REFUSAL (M1107)
    bool autotuneSamples = false; // Cap:AUTOTUNE_SAMPLES (M303 R<ms>)
    bool jobLineCount = false;    // Cap:JOB_LINE_COUNT (M1108)
    bool feedHold = false;        // Cap:FEED_HOLD (the out-of-band hold and resume bytes)
    bool execReport = false;      // Cap:EXEC_REPORT (echo:exec: the job line the robot executes)
    bool bareStops = false;       // Cap:BARE_STOPS (bare M112/M410/M108 taken in CRC framing: an ok, no Resend)
    bool trace = false;           // Cap:TRACE (M1109: TR sample lines, docs/protocol.md "Trace")
    int rxBufferBytes = 0;        // Cap:RX_BUFFER: bytes of lines the firmware holds unread (0: not reported)
    int traceMaxHz = 0;           // Cap:TRACE_MAX_HZ: the highest M1109 S it takes (0: not reported)
    QStringList capabilities;     // every "Cap:NAME:VALUE" as "NAME:VALUE"
    bool isDeltaStudio() const { return Dialect::fromFirmwareName(firmwareName).kind() == DialectKind::DeltaStudio; }
};

// The firmware's answer to one queued command.
struct CommandReply {
    quint64 id = 0;
    bool accepted = false; // ok without an error: the line is in the firmware's command buffer
    QString error;         // why it was refused ("not homed: send G28"), or "cancelled", "link lost", ...
    QStringList lines;     // text lines that came in between the previous ok and this one
};

enum class Emergency {
    Stop,      // M112: motors off, alarm ESTOP (needs M999)
    QuickStop, // M410: motion stops, queue flushed, no alarm (as byte 0x85 with Cap:JOG_CANCEL_BYTE: no reply in any
               // framing)
    Break,     // M108: break out of a wait
    JogCancel, // byte 0x85 (M410 when the firmware lacks Cap:JOG_CANCEL_BYTE)
    FeedHold,  // byte 0x81: decelerate along the path and hold (Cap:FEED_HOLD; nothing without it)
    Resume,    // byte 0x82: go on from the hold
};

class LineProtocol : public QObject {
    Q_OBJECT
public:
    struct Options {
        int bannerWaitMs = 1200;       // wait this long for "start" after opening before probing
        int handshakeTimeoutMs = 5000; // no usable reply to M110/M115 in this time: fail
        int replyTimeoutMs = 2500;     // lines in flight and nothing received: resend (busy resets it)
        // The same when every line in flight is one the firmware answers as soon as it reads it
        // (CRC framing only: a repeat is harmless there); 0: always replyTimeoutMs.
        int quickReplyTimeoutMs = 200;
        int maxTimeouts = 6; // nothing readable for maxTimeouts × replyTimeoutMs: the link is dead
        int maxWindow = 64;  // never more lines in flight than this, whatever B says
        // Bytes of lines on the wire the firmware has not confirmed; 0: from its Cap:RX_BUFFER
        // (half of it, see byteBudget()), kDefaultUnconfirmedBytes when it reports none.
        int maxUnconfirmedBytes = 0;
        bool useCrc = true;     // switch to CRC framing when the firmware offers it
        int resumeWaitMs = 300; // after a reopen, wait this long for a "start" (a board reset)
    };
    enum class State { Closed, Handshaking, Ready, Failed };

    explicit LineProtocol(Transport* transport, QObject* parent = nullptr);
    LineProtocol(Transport* transport, Options options, QObject* parent = nullptr);
    ~LineProtocol() override;

    // The transport was just opened: handshake from scratch (M110 N0, M115, M1100). Emits ready()
    // or failed(). Any queued or unconfirmed line is dropped (finished with "firmware restarted").
    void begin();
    // The transport was reopened after linkLost and the firmware kept running: keep the line
    // numbering and the framing, resend every unconfirmed line. Emits ready(), or
    // firmwareRestarted() when a "start" shows the board reset on reopen.
    void resume();
    // The transport is gone: stop the timers, keep the unconfirmed lines for resume().
    void suspend();

    // Queues a command (comment-free, at most kMaxCommandBytes). Returns its id (>0), or 0 when
    // the text does not fit a line (see lastRefusal()). runS: the time the command keeps the
    // robot busy as planned by the sender (a move's length over its feed; 0: unknown or none);
    // while the planner is full the firmware may stay silent that long, and no longer
    // (pendingRunS()).
    quint64 send(const QString& command, double runS = 0);
    QString lastRefusal() const { return lastRefusal_; }
    // Writes an emergency command or byte at once, ahead of every queued line. dropQueued
    // also cancels the lines not yet sent (they finish with "cancelled").
    void emergency(Emergency e, bool dropQueued = true);
    // Cancels the lines not yet sent; returns how many.
    int dropQueued();

    State state() const { return state_; }
    const FirmwareInfo& firmware() const { return info_; }
    bool crcActive() const { return crcActive_; }
    int queuedCount() const { return int(queue_.size()); }
    // Lines sent whose ok has not come yet.
    int inFlightCount() const { return int(sent_.size()); }
    // Lines sent that the firmware has not confirmed having.
    int unconfirmedCount() const { return int(nextNumber_ - 1 - acked_); }
    bool isIdle() const { return queue_.empty() && sent_.empty(); }
    // The largest line number the firmware has confirmed having.
    long confirmedLineNumber() const { return acked_; }
    // The largest line number whose ok has come.
    long completedLineNumber() const { return completed_; }
    int capacity() const { return capacity_; }
    // The firmware's planner size: the most free slots (P) an ok reported (0 before any).
    int plannerSlots() const { return plannerSlots_; }
    // Bytes of lines on the wire the firmware has not confirmed, and the most the client allows.
    std::size_t unconfirmedBytes() const;
    std::size_t byteBudget() const;
    // The planned run time (send()'s runS) of every line sent whose ok has not come, and of the
    // lines answered that the firmware's planner may still hold (as many of the last ones as its
    // last ok's P says are planned: the most P seen less that P).
    double pendingRunS() const;
    // How long the firmware may take over what it holds and what is in flight: the reply
    // timeouts (maxTimeouts × replyTimeoutMs) plus kPendingRunMargin × pendingRunS(). A firmware
    // whose last ok said the planner is full may stay silent that long, and no longer.
    qint64 pendingBoundMs() const;
    // Since the last readable line from the firmware (position auto-reports aside).
    qint64 silentMs() const { return heard_.isValid() ? heard_.elapsed() : 0; }
    static constexpr double kPendingRunMargin = 2.0; // planned time without acceleration: real moves are slower

    struct Stats {
        std::uint64_t linesSent = 0;   // first sends
        std::uint64_t linesResent = 0; // repeats (Resend, timeout, resume)
        std::uint64_t bytesWritten = 0;
        std::uint64_t bytesReceived = 0;
        std::uint64_t resendRequests = 0;
        std::uint64_t timeouts = 0;
        std::uint64_t plannerProbes = 0;    // timeouts while the planner was full that wrote a probe
        std::uint64_t droppedReplies = 0;   // firmware lines dropped for a bad CRC or garbage
        std::uint64_t handshakeRetries = 0; // handshake lines asked again (no ok, or a garbled answer)
        std::uint64_t framingResyncs = 0;   // plain replies while CRC framing was expected: renegotiated
    };
    const Stats& stats() const { return stats_; }

signals:
    void ready();
    void failed(const QString& reason);
    void replied(const delta::device::CommandReply& reply);
    // A text line that is no protocol reply (position reports, M119, CAP:, echo:, Cap:).
    void received(const QString& line);
    // For a console: every line written (outgoing = true) or read.
    void consoleLine(bool outgoing, const QString& text);
    void busy(const QString& what);
    void alarm(const QString& code, const QString& text);
    void action(const QString& name, const QString& args);
    // "start" arrived outside the handshake: the firmware reset; everything in flight is lost.
    void firmwareRestarted();
    void resending(long fromLine, const QString& why);
    // Which framing the link runs in when that is news: plain because the firmware offers no CRC
    // framing, a framing mismatch found and being repaired, CRC framing back.
    void framingNote(const QString& text);
    // The firmware stopped answering: nothing readable for maxTimeouts × replyTimeoutMs, or,
    // while its last ok said the planner is full, for pendingBoundMs().
    void linkDead(const QString& reason);
    // The firmware confirmed having every line through this wire number (custody, not execution).
    void confirmed(long lineNumber);
    // Nothing queued, nothing in flight.
    void drained();

private:
    struct Entry {
        quint64 id = 0; // 0: internal (emergency line)
        std::string command;
        double runS = 0;           // send()'s planned run time
        long number = -1;          // assigned when first sent
        std::size_t wireBytes = 0; // framed, with its '\n'
    };
    static constexpr std::size_t kDefaultUnconfirmedBytes = 192;
    static constexpr int kRxMarginBytes = 16; // emergency lines and the blank line of a timeout
    static constexpr int kMinWindow = 4;      // the adaptive window never shrinks below this
    enum class Phase { None, Banner, ResetLine, Capabilities, Crc, CrcCheck, Resume };

    void onData(const QByteArray& bytes);
    void onLine(std::string_view raw);
    bool takeCrcLine(bool handshaking);
    bool takePlainLine(std::string_view text, bool handshaking);
    void onReply(const Reply& r);
    void onOk(const Reply& r);
    void onError(const Reply& r);
    void handshakeReply(const Reply& r, bool crcFramed);
    void handshakeText(const Reply& r, bool crcFramed);
    void handshakeOk(const Reply& r, bool crcFramed);
    void capabilitiesOk(bool crcFramed, bool clean);
    void emitAlarmOrAction(const Reply& r);
    // Writes a handshake phase's line, numbered `number`, and arms its retry.
    void sendPhaseLine(long number, const std::string& command, bool leadingNewline);
    void takeCapability(FirmwareInfo& info, const QString& line);
    void mergeName();
    void checkedCapabilities(bool clean);
    void probe();
    void finishHandshake();
    void fail(const QString& reason);
    void onReplyTimeout();
    void onPhaseTimeout();
    void pump();
    void writeEntry(const Entry& e);
    std::string frame(long number, const std::string& command) const;
    int lineWindow() const; // lines without their ok at most
    int lineWindowCeiling() const;
    void shrinkWindow();
    // After a reply timeout: an empty line, then the unconfirmed lines again (or the last line).
    void repeatUnconfirmed(const QString& why);
    void writeRaw(const std::string& bytes, bool console = true);
    void confirmThrough(long number);
    void handleResend(long want);
    void completeThrough(long number, const QString& refusal);
    void finish(const Entry& e, bool accepted, const QString& error, bool takeLines);
    void framingChangedBy(const std::string& command);
    void dropAll(const QString& why);
    void rewind(const QString& why);
    const Entry* entry(long number) const;
    void armReplyTimer();
    bool answersAtOnce(const std::string& command) const;
    int replyWaitMs() const;

    Transport* transport_;
    Options opt_;
    State state_ = State::Closed;
    Phase phase_ = Phase::None;
    FirmwareInfo info_;

    std::deque<Entry> queue_; // not yet numbered
    std::deque<Entry> sent_;  // numbered, not finished: numbers completed_+1 .. nextNumber_-1
    long completed_ = 0;      // the last line whose ok came
    long acked_ = 0;          // the firmware has every line through this number
    long resendFrom_ = 1;     // lines resendFrom_ .. nextNumber_-1 are to be written (again)
    long nextNumber_ = 1;     // number for the next new line
    quint64 nextId_ = 1;
    int capacity_ = 1;   // the firmware's command buffer size (largest B seen)
    double window_ = 64; // the adaptive window in lines (see lineWindow())
    int plannerFree_ = -1;
    int plannerSlots_ = 0;              // the most planner slots an ok said were free
    std::deque<double> planned_;        // runS of the last lines answered, as many as may be planned
    bool crcActive_ = false;            // the firmware's replies are CRC-framed (as far as this side knows)
    bool crcLines_ = false;             // lines go CRC-framed (the firmware takes them in either framing)
    bool fwStrong_ = false;             // handshake: the latest evidence says the firmware is in CRC framing
    int plainOksInRow_ = 0;             // well-formed plain oks while CRC framing is expected
    long hsNumber_ = 0;                 // the current handshake line's number (its ok must carry it)
    std::string hsCommand_;             // and its command
    std::uint64_t hsDroppedAtSend_ = 0; // stats_.droppedReplies when it was sent
    bool hsSawName_ = false;            // its FIRMWARE_NAME line came
    FirmwareInfo hsCaps_;               // what its M115 reported so far
    QStringList hsCheckedLines_;        // CRC-checked FIRMWARE_NAME and Cap: lines of every try
    bool hsGrew_ = false;               // this try added one
    int hsCapTries_ = 0, hsStableTries_ = 0, hsPhaseRetries_ = 0;
    Phase hsResumePhase_ = Phase::None; // the phase a retry started over from
    static constexpr int kMinCapTries = 8, kStableCapTries = 4;
    bool haveN_ = false; // the firmware's oks carry N and B

    QString pendingError_;         // an Error: line waiting for its ok
    QStringList pendingLines_;     // text lines waiting for the next ok
    bool resendOkPending_ = false; // the next ok belongs to a line the framing refused
    long framingLast_ = -1;        // a framing refusal's "Last Line" whose Resend has not come (yet)
    long staleResends_ = 0;        // Resends still due from copies written before the last rewind
    int extraOks_ = 0;             // without N: oks of bare emergency lines still to come
    int timeoutsInRow_ = 0;
    int plannerProbes_ = 0;    // probes written since the last ok while the planner was full
    bool dispatching_ = false; // inside onData: send() leaves the pumping to it

    std::string rx_;
    std::uint64_t garbageBytes_ = 0;
    bool sawText_ = false;
    QTimer replyTimer_;
    QTimer phaseTimer_;
    QElapsedTimer handshakeClock_;
    QElapsedTimer heard_; // since the last readable line (auto-reports aside)
    QString lastRefusal_;
    Stats stats_;
};

} // namespace delta::device

Q_DECLARE_METATYPE(delta::device::CommandReply)
