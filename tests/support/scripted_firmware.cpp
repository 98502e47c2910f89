// ScriptedFirmware: a stock Marlin delta's transcript replayed on a pty.
#include "scripted_firmware.h"

#include <QFile>
#include <QRegularExpression>
#include <QTextStream>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

namespace {
void makeRaw(int fd) {
    termios t{};
    if (tcgetattr(fd, &t) == 0) {
        cfmakeraw(&t);
        tcsetattr(fd, TCSANOW, &t);
    }
}

QString firstWord(const QString& command) {
    return command.section(QLatin1Char(' '), 0, 0).toUpper();
}

// Commands a stock Marlin delta has whose only reply is the ok (G0/G1 moves, G90/G91/G92 modes, M400, G28's
// report is in the transcript).
bool okOnly(const QString& word) {
    static const QStringList words{"G0", "G1", "G28", "G90", "G91", "G92", "M110", "M400"};
    return words.contains(word);
}

bool isMove(const QString& word) {
    return word == QLatin1String("G0") || word == QLatin1String("G1");
}

// Waits for the planner to empty before it runs (G28 homes from rest, M400 waits for the moves).
bool waitsForPlanner(const QString& word) {
    return word == QLatin1String("G28") || word == QLatin1String("M400");
}
} // namespace

bool MarlinTranscript::load(const QString& path, MarlinTranscript& out, QString* error) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly | QIODevice::Text)) {
        *error = QStringLiteral("%1: cannot open: %2").arg(path, f.errorString());
        return false;
    }
    MarlinTranscript t;
    QTextStream in(&f);
    int lineNo = 0;
    while (!in.atEnd()) {
        const QString line = in.readLine();
        ++lineNo;
        if (line.startsWith(QLatin1Char('#')))
            continue; // the header: how the transcript was captured
        if (line.startsWith(QLatin1String(">>> "))) {
            t.exchanges.push_back({line.mid(4).trimmed(), {}});
        } else if (t.exchanges.empty()) {
            if (!line.trimmed().isEmpty()) {
                *error =
                    QStringLiteral("%1:%2: a reply line before any '>>> ' line: %3").arg(path).arg(lineNo).arg(line);
                return false;
            }
        } else {
            t.exchanges.back().replies << line;
        }
    }
    if (t.exchanges.empty()) {
        *error = QStringLiteral("%1: no '>>> ' line: not a transcript").arg(path);
        return false;
    }
    out = std::move(t);
    return true;
}

QString MarlinTranscript::defaultPath() {
    return QStringLiteral(DELTA_TEST_DATA_DIR "/marlin/marlin-2.1-delta-replies.txt");
}

ScriptedFirmware::ScriptedFirmware(MarlinTranscript transcript, Options options, QObject* parent)
    : QObject(parent), transcript_(std::move(transcript)), opt_(options) {
    plannerTimer_.setInterval(1);
    connect(&plannerTimer_, &QTimer::timeout, this, &ScriptedFirmware::drainPlanner);
}

ScriptedFirmware::~ScriptedFirmware() {
    notifier_.reset();
    if (slave_ >= 0)
        ::close(slave_);
    if (master_ >= 0)
        ::close(master_);
    if (!linkPath_.isEmpty())
        QFile::remove(linkPath_);
}

bool ScriptedFirmware::start(const QString& linkPath, QString* error) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
        *error = QStringLiteral("cannot open a pty: %1").arg(QString::fromLocal8Bit(strerror(errno)));
        return false;
    }
    const QString slavePath = QString::fromLocal8Bit(ptsname(master_));
    // Hold the slave open, raw, so that nothing is echoed before the client sets its mode.
    slave_ = ::open(slavePath.toLocal8Bit().constData(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    makeRaw(slave_);
    makeRaw(master_);
    linkPath_ = linkPath;
    QFile::remove(linkPath_);
    if (!QFile::link(slavePath, linkPath_)) {
        *error = QStringLiteral("cannot link %1 to %2").arg(linkPath_, slavePath);
        return false;
    }
    clock_.start();
    notifier_ = std::make_unique<QSocketNotifier>(master_, QSocketNotifier::Read);
    connect(notifier_.get(), &QSocketNotifier::activated, this, &ScriptedFirmware::onReadable);
    return true;
}

QStringList ScriptedFirmware::commands() const {
    QStringList out;
    for (const Taken& t : taken_)
        if (firstWord(t.command) != QLatin1String("M110"))
            out << t.command;
    return out;
}

void ScriptedFirmware::onReadable() {
    char buf[4096];
    for (;;) {
        const ssize_t n = ::read(master_, buf, sizeof buf);
        if (n <= 0)
            break;
        rx_.append(buf, int(n));
    }
    for (int nl = rx_.indexOf('\n'); nl >= 0; nl = rx_.indexOf('\n')) {
        waiting_.push_back(QString::fromLatin1(rx_.left(nl)).remove(QLatin1Char('\r')));
        rx_.remove(0, nl + 1);
    }
    process();
}

void ScriptedFirmware::process() {
    for (;;) {
        // Marlin moves lines from its receive buffer into the command buffer while a slot is free.
        while (!waiting_.empty() && int(commands_.size()) < kCommandSlots) {
            const QString line = waiting_.front();
            waiting_.pop_front();
            onLine(line);
        }
        maxWaiting_ = std::max(maxWaiting_, int(waiting_.size()));
        if (commands_.empty() || !runHead())
            return;
    }
}

void ScriptedFirmware::onLine(const QString& raw) {
    const QString line = raw.trimmed();
    if (line.isEmpty() || halted_)
        return;
    long number = -1;
    QString command = line;
    if (line.startsWith(QLatin1Char('N'))) {
        const int space = line.indexOf(QLatin1Char(' '));
        const int star = line.lastIndexOf(QLatin1Char('*'));
        bool ok = false;
        number = line.mid(1, space - 1).toLong(&ok);
        int sum = 0;
        const QByteArray bytes = line.left(star).toLatin1();
        for (char c : bytes)
            sum ^= static_cast<unsigned char>(c);
        if (!ok || space < 0 || star < 0 || line.mid(star + 1).toInt() != sum) {
            refuseFraming(QStringLiteral("Error:checksum mismatch"));
            return;
        }
        command = line.mid(space + 1, star - space - 1).trimmed();
        if (firstWord(command) == QLatin1String("M110")) {
            const QString n = command.section(QLatin1Char(' '), 1, 1);
            lastLine_ = n.startsWith(QLatin1Char('N')) ? n.mid(1).toLong() : number;
        } else if (number != lastLine_ + 1) {
            refuseFraming(QStringLiteral("Error:Line Number is not Last Line Number+1"));
            return;
        } else {
            lastLine_ = number;
        }
    }
    commands_.push_back({number, command});
    const int inFlight = int(taken_.size()) + 1 - answered_;
    maxInFlight_ = std::max(maxInFlight_, inFlight);
    taken_.push_back({number, command, inFlight, clock_.elapsed()});
}

bool ScriptedFirmware::runHead() {
    const Command head = commands_.front();
    const QString word = firstWord(head.text);
    if (isMove(word) && int(planner_.size()) >= kPlannerSlots)
        return false; // Marlin blocks in the planner until a move ends
    if (waitsForPlanner(word) && !planner_.empty())
        return false;
    if (isMove(word)) {
        const qint64 now = clock_.elapsed();
        planner_.push_back(std::max(now, planner_.empty() ? now : planner_.back()) + opt_.moveMs);
        plannerTimer_.start();
    }
    bool motion = false;
    QStringList lines = repliesFor(head.text, &motion);
    const bool hasOk = !lines.isEmpty() && lines.back().startsWith(QLatin1String("ok"));
    const bool kill = !lines.isEmpty() && !hasOk && firstWord(head.text) == QLatin1String("M112");
    if (hasOk)
        lines.removeLast();
    reply(lines);
    if (kill) {
        halted_ = true; // "PowerOff": Marlin answers nothing more
        commands_.clear();
        waiting_.clear();
        return false;
    }
    ok(head.number);
    commands_.pop_front();
    return true;
}

QStringList ScriptedFirmware::repliesFor(const QString& command, bool* motion) {
    const MarlinTranscript::Exchange* found = nullptr;
    std::size_t at = 0;
    for (std::size_t i = 0; i < transcript_.exchanges.size(); ++i) {
        if (transcript_.exchanges[i].sent != command)
            continue;
        found = &transcript_.exchanges[i];
        at = i;
        if (i > cursor_)
            break; // the first after the last motion: what the firmware said in that state
    }
    const QString word = firstWord(command);
    if (found) {
        *motion = isMove(word) || waitsForPlanner(word);
        if (*motion)
            cursor_ = at;
        return found->replies;
    }
    if (okOnly(word))
        return {QStringLiteral("ok")};
    // The transcript's form for a command Marlin does not know.
    if (const MarlinTranscript::Exchange* t = templateWith(QStringLiteral("echo:Unknown command:"))) {
        QStringList lines;
        for (const QString& l : t->replies)
            lines << (l.startsWith(QLatin1String("echo:Unknown command:"))
                          ? QStringLiteral("echo:Unknown command: \"%1\"").arg(command)
                          : l);
        return lines;
    }
    return {QStringLiteral("ok")};
}

const MarlinTranscript::Exchange* ScriptedFirmware::templateWith(const QString& replyPrefix) const {
    for (const MarlinTranscript::Exchange& e : transcript_.exchanges)
        for (const QString& l : e.replies)
            if (l.startsWith(replyPrefix))
                return &e;
    return nullptr;
}

void ScriptedFirmware::refuseFraming(const QString& errorPrefix) {
    ++framingRefusals_;
    const MarlinTranscript::Exchange* t = templateWith(errorPrefix);
    if (!t)
        return;
    static const QRegularExpression lastLine(QStringLiteral(R"(Last Line: \d+)"));
    static const QRegularExpression resend(QStringLiteral(R"(^Resend: \d+)"));
    QStringList lines;
    bool inError = false;
    for (const QString& l : t->replies) {
        if (l.startsWith(errorPrefix))
            inError = true;
        if (!inError)
            continue;
        QString s = l;
        s.replace(lastLine, QStringLiteral("Last Line: %1").arg(lastLine_));
        s.replace(resend, QStringLiteral("Resend: %1").arg(lastLine_ + 1));
        lines << s;
        if (s.startsWith(QLatin1String("ok")))
            break; // the refused line's ok ends the refusal
    }
    reply(lines);
}

void ScriptedFirmware::reply(const QStringList& lines) {
    QByteArray out;
    for (const QString& l : lines)
        out += l.toLatin1() + '\n';
    if (!out.isEmpty())
        (void)!::write(master_, out.constData(), std::size_t(out.size()));
}

void ScriptedFirmware::ok(long number) {
    ++answered_;
    // The transcript's "ok P15 B3": B counts the line being answered as still in the buffer.
    const int b = kCommandSlots - int(commands_.size());
    const int p = kPlannerSlots - int(planner_.size());
    QString line = QStringLiteral("ok");
    if (opt_.advancedOk)
        line = number >= 0 ? QStringLiteral("ok N%1 P%2 B%3").arg(number).arg(p).arg(b)
                           : QStringLiteral("ok P%1 B%2").arg(p).arg(b);
    reply({line});
}

void ScriptedFirmware::drainPlanner() {
    const qint64 now = clock_.elapsed();
    bool freed = false;
    while (!planner_.empty() && planner_.front() <= now) {
        planner_.pop_front();
        freed = true;
    }
    if (planner_.empty())
        plannerTimer_.stop();
    if (freed)
        process();
}
