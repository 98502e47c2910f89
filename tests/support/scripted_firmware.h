// ScriptedFirmware: a fake stock Marlin 2.x delta on a real pty whose every reply comes from a transcript of the real
// firmware (tests/data/marlin/marlin-2.1-delta-replies.txt, a copy of ../shared/reference's): a command the
// transcript shows gets the reply lines the firmware gave it there; the reply forms it shows (the ok, the framing
// refusals, "Unknown command") are filled in for other lines.
//
// What the fake adds, and nothing else: line numbers and checksums checked as Marlin does (the refusal lines are the
// transcript's, their "Last Line"/"Resend" numbers filled in); Marlin's command buffer (BUFSIZE 4, the "B3" of an
// idle ok) and planner (15 moves free, "P15"), taken from the transcript's oks; `ok N<n> P<free> B<free>` for a
// numbered line (the transcript header: ADVANCED_OK adds N for numbered lines), or a bare `ok` when advancedOk is
// off; each move held in the planner for moveMs; which of a command's several transcript replies is given: the
// first after the last motion command the transcript shows (so M114/M119 before and after G28 read as there). Moves
// not in the transcript (a job's) take an ok only; G90/G91/G92 take an ok (Marlin has them); any other command not
// in the transcript gets the transcript's `echo:Unknown command: "<line>"` form.
//
// Runs on the test's event loop (QSocketNotifier, QTimer): the client must be asynchronous (RobotSession is) or
// another process (deltactl).
#pragma once

#include <QElapsedTimer>
#include <QObject>
#include <QSocketNotifier>
#include <QString>
#include <QStringList>
#include <QTimer>

#include <deque>
#include <memory>
#include <vector>

// The transcript: what the host sent (">>> " lines) and everything that came back before the next one.
struct MarlinTranscript {
    struct Exchange {
        QString sent;
        QStringList replies;
    };
    std::vector<Exchange> exchanges;
    // Reads the transcript file; false with the file, line and why in *error.
    static bool load(const QString& path, MarlinTranscript& out, QString* error);
    // The transcript in the source tree (tests/data/marlin), for the tests.
    static QString defaultPath();
};

class ScriptedFirmware : public QObject {
    Q_OBJECT
public:
    struct Options {
        bool advancedOk = true; // ok N P B (Marlin's ADVANCED_OK); false: a bare "ok"
        int moveMs = 4;         // how long each move stays in the planner
    };
    // One line the fake took (framing and number good), in the order taken.
    struct Taken {
        long number = -1;      // its N (-1: unnumbered)
        QString command;       // without N and checksum
        int inFlight = 0;      // lines taken whose ok had not been written yet, this one included
        qint64 receivedMs = 0; // since start()
    };

    ScriptedFirmware(MarlinTranscript transcript, Options options, QObject* parent = nullptr);
    ~ScriptedFirmware() override;
    // Opens the pty and links it at linkPath (a path the client opens); false with why.
    bool start(const QString& linkPath, QString* error);
    QString linkPath() const { return linkPath_; }

    const std::vector<Taken>& taken() const { return taken_; }
    // The commands taken (no M110 lines), in order.
    QStringList commands() const;
    int maxInFlight() const { return maxInFlight_; }
    int framingRefusals() const { return framingRefusals_; }
    // The most lines waiting in its receive buffer while the command buffer was full.
    int maxWaitingLines() const { return maxWaiting_; }
    static constexpr int kCommandSlots = 4;  // BUFSIZE: an idle ok says B3 (the line answered still counts)
    static constexpr int kPlannerSlots = 15; // an idle ok says P15

private:
    struct Command {
        long number = -1;
        QString text;
    };
    void onReadable();
    void onLine(const QString& raw);
    void process();
    bool runHead();
    void reply(const QStringList& lines);
    void ok(long number);
    void refuseFraming(const QString& errorPrefix);
    QStringList repliesFor(const QString& command, bool* motion);
    const MarlinTranscript::Exchange* templateWith(const QString& replyPrefix) const;
    void drainPlanner();

    MarlinTranscript transcript_;
    Options opt_;
    QString linkPath_;
    int master_ = -1, slave_ = -1;
    std::unique_ptr<QSocketNotifier> notifier_;
    QTimer plannerTimer_;
    QElapsedTimer clock_;
    QByteArray rx_;
    std::deque<QString> waiting_;  // lines read while the command buffer was full
    std::deque<Command> commands_; // the command buffer (head: the one executing)
    std::deque<qint64> planner_;   // each planned move's end time (ms since start)
    long lastLine_ = 0;
    std::size_t cursor_ = 0; // the transcript exchange of the last motion command matched
    bool halted_ = false;
    int answered_ = 0;
    std::vector<Taken> taken_;
    int maxInFlight_ = 0, framingRefusals_ = 0, maxWaiting_ = 0;
};
