// DeltactlProcess: deltactl run as a user would, with its job records in a test's own state folder.
#pragma once

#include <QByteArray>
#include <QJsonObject>
#include <QProcess>
#include <QProcessEnvironment>
#include <QString>
#include <QStringList>

// One deltactl invocation run to its end: its exit code (-1 when it timed out or crashed) and what it wrote.
struct DeltactlRun {
    int exitCode = -1;
    QByteArray out, err;
    QByteArray both() const { return "stdout:\n" + out + "\nstderr:\n" + err; }
    QJsonObject json() const; // stdout as a JSON object (empty when it is not one)
};
// Runs deltactl with `args` (and `env`, the test's environment by default) until it ends, blocking; on a timeout it
// is killed and `err` says "timed out".
DeltactlRun runDeltactl(const QStringList& args,
                        const QProcessEnvironment& env = QProcessEnvironment::systemEnvironment(),
                        int timeoutMs = 120000);

class DeltactlProcess {
public:
    // deltactl's job records go to `stateDir` (XDG_STATE_HOME).
    explicit DeltactlProcess(const QString& stateDir);
    void start(const QStringList& args);
    // Runs to the end, blocking; the exit code, -1 when it did not end within `ms`, -2 when it crashed.
    int run(const QStringList& args, int ms);
    // Pumps the event loop (a proxy or a session may run on it) until deltactl ends or `ms` pass.
    bool finish(int ms);
    // Everything it wrote so far (stdout, then stderr).
    QString output();

    struct Outcome {
        bool ended;     // within the time given
        double wallS;   // from its start until it ended or the time was up
        QString output; // everything it wrote
    };
    // start(), then finish(ms); killed when it did not end.
    Outcome runPumping(const QStringList& args, int ms);

    QProcess process;
};
