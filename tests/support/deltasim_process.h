// DeltasimProcess: runs deltasim --pty for a test, waits until it is ready and hands back its link path, its
// executed-line log (and its truth log, when asked for), and stops it cleanly.
#pragma once

#include <QProcess>
#include <QStringList>
#include <QTemporaryDir>

class DeltasimProcess {
public:
    // What deltasim writes besides the executed-line log: --truth-log <dir>/truth.log (the plant's true state).
    enum class Logs { Executed, ExecutedAndTruth };

    // Starts `deltasim --pty --link <dir>/deltasim-e2e --exec-log <dir>/exec.log` plus `extraArgs`, and waits until
    // it has printed its pty's path (it is ready then).
    bool start(const QStringList& extraArgs, QString* error, Logs logs = Logs::Executed);
    // SIGTERM, then SIGKILL after `ms`; true when deltasim ended by itself with exit code 0.
    bool stop(int ms = 3000);
    ~DeltasimProcess();
    bool running() const { return process_.state() == QProcess::Running; }
    QString linkPath() const { return dir_.filePath(QStringLiteral("deltasim-e2e")); }
    QString ptyPath() const { return pty_; }
    QString dirPath() const { return dir_.path(); }
    QString truthLogPath() const { return dir_.filePath(QStringLiteral("truth.log")); }
    // Every line the firmware executed so far.
    QStringList executedLines() const;

private:
    QTemporaryDir dir_;
    QProcess process_;
    QString pty_;
};
