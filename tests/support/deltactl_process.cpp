// DeltactlProcess: the deltactl binary of this build (DELTACTL_PATH).
#include "deltactl_process.h"

#include <QElapsedTimer>
#include <QJsonDocument>
#include <QProcessEnvironment>
#include <QTest>

QJsonObject DeltactlRun::json() const {
    return QJsonDocument::fromJson(out).object();
}

DeltactlRun runDeltactl(const QStringList& args, const QProcessEnvironment& env, int timeoutMs) {
    QProcess p;
    p.setProcessEnvironment(env);
    p.start(QStringLiteral(DELTACTL_PATH), args);
    DeltactlRun r;
    if (!p.waitForFinished(timeoutMs)) {
        p.kill();
        p.waitForFinished(1000);
        r.err = "timed out";
        return r;
    }
    r.exitCode = p.exitStatus() == QProcess::NormalExit ? p.exitCode() : -1;
    r.out = p.readAllStandardOutput();
    r.err = p.readAllStandardError();
    return r;
}

DeltactlProcess::DeltactlProcess(const QString& stateDir) {
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.insert(QStringLiteral("XDG_STATE_HOME"), stateDir);
    process.setProcessEnvironment(env);
}

void DeltactlProcess::start(const QStringList& args) {
    process.start(QStringLiteral(DELTACTL_PATH), args);
}

int DeltactlProcess::run(const QStringList& args, int ms) {
    start(args);
    if (!process.waitForFinished(ms))
        return -1;
    return process.exitStatus() == QProcess::NormalExit ? process.exitCode() : -2;
}

bool DeltactlProcess::finish(int ms) {
    QElapsedTimer t;
    t.start();
    while (process.state() != QProcess::NotRunning && t.elapsed() < ms)
        QTest::qWait(20);
    return process.state() == QProcess::NotRunning;
}

QString DeltactlProcess::output() {
    return QString::fromLocal8Bit(process.readAllStandardOutput() + process.readAllStandardError());
}

DeltactlProcess::Outcome DeltactlProcess::runPumping(const QStringList& args, int ms) {
    QElapsedTimer t;
    t.start();
    start(args);
    const bool ended = finish(ms);
    const double wallS = t.elapsed() / 1000.0;
    const QString out = output();
    if (!ended)
        process.kill();
    return {ended, wallS, out};
}
