// A test's side of a firmware serial link: starts deltasim (tests/support's DeltasimProcess) or the simavr harness with
// a pty symlink, writes lines, waits for replies.
#pragma once

#include "deltasim_process.h"

#include <QByteArray>
#include <QElapsedTimer>
#include <QProcess>
#include <QRegularExpression>
#include <QString>
#include <QStringList>
#include <QTemporaryDir>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <csignal>

namespace delta::fil {

class FirmwareLink {
public:
    ~FirmwareLink() { stop(); }

    // Starts deltasim on a pty with `args` (DeltasimProcess: it is ready once it has printed its pty) and opens its
    // link.
    bool startDeltasim(const QStringList& args, QString* why) {
        if (!sim_.start(args, why))
            return false;
        return open(sim_.linkPath(), QStringLiteral("deltasim"), why);
    }

    // Starts `program args... --link <dir>/port` (the simavr harness) and opens the link once it appears.
    bool start(const QString& program, QStringList args, QString* why) {
        if (!dir_.isValid())
            return fail(why, "no temporary directory");
        const QString link = dir_.filePath("port");
        args << "--link" << link;
        process_.setProgram(program);
        process_.setArguments(args);
        process_.setProcessChannelMode(QProcess::ForwardedErrorChannel);
        process_.start();
        if (!process_.waitForStarted(10000))
            return fail(why, "cannot start " + program);
        return open(link, program, why);
    }

    void stop() {
        if (fd_ >= 0)
            ::close(fd_);
        fd_ = -1;
        sim_.stop();
        if (process_.state() == QProcess::Running) {
            process_.terminate();
            if (!process_.waitForFinished(10000))
                process_.kill();
            process_.waitForFinished(5000);
        }
    }

    // A signal to the simavr harness (its tick statistics).
    void signal(int sig) {
        if (process_.state() == QProcess::Running)
            ::kill(static_cast<pid_t>(process_.processId()), sig);
    }

    void send(const QByteArray& line) {
        const QByteArray bytes = line + "\n";
        log_ += "> " + line + "\n";
        qsizetype done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::write(fd_, bytes.constData() + done, static_cast<size_t>(bytes.size() - done));
            if (n > 0)
                done += n;
            else
                ::usleep(1000);
        }
    }

    // Reads lines until one matches `until` (returned) or timeoutMs passes (empty). Every line
    // read is appended to lines() and log().
    QString waitFor(const QRegularExpression& until, int timeoutMs) {
        QElapsedTimer t;
        t.start();
        for (;;) {
            while (true) {
                const qsizetype nl = pending_.indexOf('\n');
                if (nl < 0)
                    break;
                const QString line = QString::fromLatin1(pending_.left(nl)).trimmed();
                pending_.remove(0, nl + 1);
                if (line.isEmpty())
                    continue;
                lines_ << line;
                log_ += line + "\n";
                if (until.match(line).hasMatch())
                    return line;
            }
            const qint64 left = timeoutMs - t.elapsed();
            if (left <= 0)
                return {};
            pollfd p{fd_, POLLIN, 0};
            if (::poll(&p, 1, static_cast<int>(left < 200 ? left : 200)) > 0) {
                char buf[4096];
                const ssize_t n = ::read(fd_, buf, sizeof buf);
                if (n > 0)
                    pending_.append(buf, n);
            }
        }
    }

    // Sends a line and waits for its "ok". Returns the ok line, or the last Error: line that came
    // before it (a refused line gets Error: then ok), or an empty string on a timeout.
    QString command(const QByteArray& line, int timeoutMs) {
        send(line);
        return waitForOk(timeoutMs);
    }

    QString waitForOk(int timeoutMs) {
        QElapsedTimer t;
        t.start();
        QString error;
        for (;;) {
            const int left = static_cast<int>(timeoutMs - t.elapsed());
            const QString l = left > 0 ? waitFor(QRegularExpression("^(ok\\b|Error:)"), left) : QString();
            if (l.isEmpty())
                return {};
            if (l.startsWith("Error:")) {
                error = l;
                continue;
            }
            return error.isEmpty() ? l : error;
        }
    }

    // Waits until each pattern has matched a line in lines() (those already there count), in any
    // order: the firmware may interleave an alarm and a command's own ending either way.
    bool waitForAll(const QList<QRegularExpression>& patterns, int timeoutMs) {
        QElapsedTimer t;
        t.start();
        for (;;) {
            bool all = true;
            for (const QRegularExpression& p : patterns) {
                bool seen = false;
                for (const QString& l : lines_)
                    seen = seen || p.match(l).hasMatch();
                all = all && seen;
            }
            if (all)
                return true;
            const int left = static_cast<int>(timeoutMs - t.elapsed());
            if (left <= 0)
                return false;
            waitFor(QRegularExpression("^$"), left < 200 ? left : 200);
        }
    }

    QStringList& lines() { return lines_; }
    const QString& log() const { return log_; }

private:
    // Opens `link` (raw) once it appears, within 20 s, while `program` runs.
    bool open(const QString& link, const QString& program, QString* why) {
        QElapsedTimer t;
        t.start();
        while (fd_ < 0 && t.elapsed() < 20000) {
            if (!running())
                return fail(why, program + " exited early");
            fd_ = ::open(link.toLocal8Bit().constData(), O_RDWR | O_NOCTTY | O_NONBLOCK);
            if (fd_ < 0)
                ::usleep(20000);
        }
        if (fd_ < 0)
            return fail(why, "no pty link from " + program);
        termios tio{};
        tcgetattr(fd_, &tio);
        cfmakeraw(&tio);
        tcsetattr(fd_, TCSANOW, &tio); // TCSANOW: keep the banner already waiting
        return true;
    }
    bool running() const { return process_.state() == QProcess::Running || sim_.running(); }

    static bool fail(QString* why, const QString& text) {
        if (why)
            *why = text;
        return false;
    }

    DeltasimProcess sim_;
    QTemporaryDir dir_;
    QProcess process_;
    int fd_ = -1;
    QByteArray pending_;
    QStringList lines_;
    QString log_;
};

} // namespace delta::fil
