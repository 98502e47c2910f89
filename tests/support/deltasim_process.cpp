// DeltasimProcess: start, wait for the pty path on stdout, stop with SIGTERM.
#include "deltasim_process.h"

#include <QFile>

bool DeltasimProcess::start(const QStringList& extraArgs, QString* error, Logs logs) {
    QStringList args{QStringLiteral("--pty"), QStringLiteral("--link"), linkPath(), QStringLiteral("--exec-log"),
                     dir_.filePath(QStringLiteral("exec.log"))};
    if (logs == Logs::ExecutedAndTruth)
        args << QStringLiteral("--truth-log") << truthLogPath();
    args << extraArgs;
    process_.setProcessChannelMode(QProcess::ForwardedErrorChannel);
    process_.start(QStringLiteral(DELTASIM_PATH), args);
    if (!process_.waitForStarted(5000) || !process_.waitForReadyRead(5000)) {
        *error = QStringLiteral("deltasim did not start: %1").arg(process_.errorString());
        return false;
    }
    pty_ = QString::fromLocal8Bit(process_.readLine()).trimmed();
    if (pty_.isEmpty())
        *error = QStringLiteral("deltasim printed no pty path");
    return !pty_.isEmpty();
}

bool DeltasimProcess::stop(int ms) {
    if (process_.state() == QProcess::NotRunning)
        return false;
    process_.terminate();
    if (process_.waitForFinished(ms))
        return process_.exitStatus() == QProcess::NormalExit && process_.exitCode() == 0;
    process_.kill();
    process_.waitForFinished(1000);
    return false;
}

DeltasimProcess::~DeltasimProcess() {
    stop();
}

QStringList DeltasimProcess::executedLines() const {
    QFile f(dir_.filePath(QStringLiteral("exec.log")));
    if (!f.open(QIODevice::ReadOnly))
        return {};
    QStringList out;
    while (!f.atEnd())
        out << QString::fromLatin1(f.readLine()).trimmed();
    return out;
}
