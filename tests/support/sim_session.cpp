// SimSession and the session waits.
#include "sim_session.h"

#include <QSignalSpy>
#include <QTest>

#include <memory>

using namespace delta;
using namespace delta::device;

bool connectSession(RobotSession& s, const QString& port, int timeoutMs) {
    if (qEnvironmentVariableIsSet("DELTA_E2E_TRACE"))
        QObject::connect(&s, &RobotSession::consoleLine, &s,
                         [](bool out, const QString& t) { qInfo("%s %s", out ? ">" : "<", qPrintable(t)); });
    QSignalSpy up(&s, &RobotSession::connected);
    if (!s.connectTo(port))
        return false;
    return up.wait(timeoutMs) || up.count() == 1;
}

bool connectInProcess(RobotSession& s, const SimTransport::Options& options, int timeoutMs) {
    QSignalSpy up(&s, &RobotSession::connected);
    if (!s.connectTransport(std::make_unique<SimTransport>(options)))
        return false;
    if (!up.wait(timeoutMs) && up.isEmpty())
        return false;
    return QTest::qWaitFor([&] { return s.protocol()->isIdle(); }, timeoutMs);
}

bool settled(const RobotSession& s, int timeoutMs) {
    return QTest::qWaitFor([&] { return s.settled(); }, timeoutMs);
}

bool homeAndSettle(RobotSession& s, QString* error, int timeoutMs) {
    const Result r = s.home();
    if (!r) {
        *error = r.message();
        return false;
    }
    if (!settled(s, timeoutMs) || s.homed() != Homed::Yes) {
        *error = QStringLiteral("homing did not finish (state %1)").arg(QLatin1String(robotStateName(s.state())));
        return false;
    }
    return true;
}

SimSession::SimSession(const RobotProfile& profile) : session(profile) {}

bool SimSession::start(const QStringList& simArgs, QString* error, DeltasimProcess::Logs logs, int idleMs) {
    if (!sim.start(simArgs, error, logs))
        return false;
    if (!connectSession(session, sim.linkPath())) {
        *error = QStringLiteral("no connection to deltasim at %1 (state %2)")
                     .arg(sim.linkPath(), QLatin1String(robotStateName(session.state())));
        return false;
    }
    if (idleMs >= 0 && !QTest::qWaitFor([&] { return session.protocol()->isIdle(); }, idleMs)) {
        *error = QStringLiteral("the session's first queries were still outstanding after %1 ms").arg(idleMs);
        return false;
    }
    return true;
}

bool SimSession::startHomed(const QStringList& simArgs, QString* error, int homeTimeoutMs) {
    return start(simArgs, error) && homeAndSettle(session, error, homeTimeoutMs);
}
