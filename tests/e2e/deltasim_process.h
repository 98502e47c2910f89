// DeltasimProcess: runs deltasim --pty for a test and hands back its link path and exec log.
#pragma once

#include <QProcess>
#include <QStringList>
#include <QTemporaryDir>

class DeltasimProcess {
public:
    // Starts `deltasim --pty --link <dir>/deltasim-e2e --exec-log <dir>/exec.log` plus `extraArgs`.
    bool start(const QStringList& extraArgs, QString* error);
    ~DeltasimProcess();
    QString linkPath() const { return dir_.filePath(QStringLiteral("deltasim-e2e")); }
    QString ptyPath() const { return pty_; }
    QString dirPath() const { return dir_.path(); }
    // Every line the firmware executed so far.
    QStringList executedLines() const;

private:
    QTemporaryDir dir_;
    QProcess process_;
    QString pty_;
};
