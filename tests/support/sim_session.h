// The connected-session fixture: a RobotSession connected over deltasim's pty (SimSession) or to the in-process
// simulated robot (connectInProcess), and the waits every test on a connected session needs (connected, settled,
// homed).
#pragma once

#include "deltasim_process.h"

#include "core/profile/robot_profile.h"
#include "device/robot_session.h"
#include "device/sim_transport.h"

#include <QString>
#include <QStringList>

// Connects `s` to `port` and waits up to `timeoutMs` for the handshake (RobotSession::connected). With
// DELTA_E2E_TRACE set, every console line is printed.
bool connectSession(delta::device::RobotSession& s, const QString& port, int timeoutMs = 8000);

// Connects `s` to the in-process simulated robot (SimTransport with `options`: the real firmware core and plant, no
// pty) and waits up to `timeoutMs` for the handshake and again until nothing is outstanding on the wire.
bool connectInProcess(delta::device::RobotSession& s, const delta::device::SimTransport::Options& options,
                      int timeoutMs = 5000);

// Idle, nothing outstanding on the wire (the M114 after a motion has come back), within `timeoutMs`.
bool settled(const delta::device::RobotSession& s, int timeoutMs);

// Homes (G28) and waits until the robot reports itself homed and settled; false with the reason otherwise.
bool homeAndSettle(delta::device::RobotSession& s, QString* error, int timeoutMs = 120000);

// deltasim on a pty and a RobotSession (on `profile`) connected to it. The session ends before deltasim does.
class SimSession {
public:
    explicit SimSession(const delta::RobotProfile& profile = delta::RobotProfile::thesisPrototype());

    // Starts deltasim with `simArgs`, connects, and waits up to `idleMs` (wall clock) until nothing is outstanding on
    // the wire (idleMs < 0: does not wait; a test that waits in the robot's own time does that itself).
    bool start(const QStringList& simArgs, QString* error, DeltasimProcess::Logs logs = DeltasimProcess::Logs::Executed,
               int idleMs = 5000);
    // start() and then homeAndSettle().
    bool startHomed(const QStringList& simArgs, QString* error, int homeTimeoutMs = 120000);

    DeltasimProcess sim;
    delta::device::RobotSession session;
};
