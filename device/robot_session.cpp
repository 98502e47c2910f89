// RobotSession: connection and reconnection, state machine, report parsing, and the refusing command API.
#include "device/robot_session.h"

#include "core/base/number_format.h"
#include "core/portable/command_rules.h"
#include "core/portable/crc16.h"
#include "core/portable/protocol.h"
#include "device/frame.h"
#include "device/serial_transport.h"
#ifdef DELTA_HAVE_SIM_ROBOT
#include "device/sim_transport.h"
#endif

#include <QEventLoop>

#include <cmath>

namespace delta::device {

const char* robotStateName(RobotState s) {
    switch (s) {
    case RobotState::Disconnected:
        return "disconnected";
    case RobotState::Connecting:
        return "connecting";
    case RobotState::Idle:
        return "idle";
    case RobotState::Homing:
        return "homing";
    case RobotState::Jogging:
        return "jogging";
    case RobotState::Running:
        return "running";
    case RobotState::Pausing:
        return "pausing";
    case RobotState::Paused:
        return "paused";
    case RobotState::Alarm:
        return "alarm";
    }
    return "?";
}

// ---- report parsers ------------------------------------------------------------------------------

namespace {
// "K:v" words of a line into a lookup; the word "Count" switches to the count keys.
bool wordValue(const QStringList& words, const QString& key, double& out) {
    for (const QString& w : words) {
        if (w.startsWith(key) && w.size() > key.size()) {
            bool ok = false;
            out = w.mid(key.size()).toDouble(&ok);
            return ok;
        }
    }
    return false;
}
} // namespace

bool parsePosition(const QString& line, RobotPosition& out) {
    if (!line.startsWith(QLatin1String("X:")))
        return false;
    const int count = line.indexOf(QLatin1String(" Count "));
    if (count < 0)
        return false;
    const QStringList cart = line.left(count).split(QLatin1Char(' '), Qt::SkipEmptyParts);
    const QStringList enc = line.mid(count + 7).split(QLatin1Char(' '), Qt::SkipEmptyParts);
    RobotPosition p;
    double a = 0, b = 0, c = 0;
    if (!wordValue(enc, QStringLiteral("A:"), a) || !wordValue(enc, QStringLiteral("B:"), b) ||
        !wordValue(enc, QStringLiteral("C:"), c))
        return false;
    if (line.left(count) == QLatin1String(portable::protocol::kPositionUnknown)) {
        p.cartesianKnown = false;
    } else {
        if (!wordValue(cart, QStringLiteral("X:"), p.xMm) || !wordValue(cart, QStringLiteral("Y:"), p.yMm) ||
            !wordValue(cart, QStringLiteral("Z:"), p.zMm))
            return false;
        p.cartesianKnown = true;
    }
    p.counts = {qint32(a), qint32(b), qint32(c)};
    out = p;
    return true;
}

bool parseJobLineCount(const QString& line, JobLineCount& out) {
    // "echo:M1108 T<tag> J<lines> S<0|1>"
    const QString prefix = QString::fromLatin1(portable::protocol::kJobCountReport);
    if (!line.startsWith(prefix))
        return false;
    const QStringList w = line.mid(prefix.size() - 1).split(QLatin1Char(' '), Qt::SkipEmptyParts);
    if (w.size() != 3 || !w[0].startsWith(QLatin1Char('T')) || !w[1].startsWith(QLatin1Char('J')) ||
        !w[2].startsWith(QLatin1Char('S')))
        return false;
    bool a = false, b = false, c = false;
    JobLineCount j;
    j.tag = w[0].mid(1).toInt(&a);
    j.lines = w[1].mid(1).toULongLong(&b);
    const int s = w[2].mid(1).toInt(&c);
    if (!a || !b || !c || (s != 0 && s != 1))
        return false;
    j.counting = s == 1;
    out = j;
    return true;
}

bool isRoutineReport(const QString& line) {
    if (line.startsWith(QLatin1String("ok")) || line == QLatin1String(portable::protocol::kBusy) ||
        line.startsWith(QLatin1String(portable::protocol::kTracePrefix)))
        return true;
    RobotPosition p;
    if (parsePosition(line, p))
        return true;
    ExecReport x;
    return parseExecReport(line, x) && x.event == ExecReport::Event::None;
}

bool parseExecReport(const QString& line, ExecReport& out) {
    // "echo:exec T<tag> J<line> P<per mille>[ held|resumed|stopped|alarm]"
    namespace pr = portable::protocol;
    const QString prefix = QString::fromLatin1(pr::kExecReport);
    if (!line.startsWith(prefix))
        return false;
    const QStringList w = line.mid(prefix.size() - 1).split(QLatin1Char(' '), Qt::SkipEmptyParts);
    if (w.size() < 3 || w.size() > 4 || !w[0].startsWith(QLatin1Char('T')) || !w[1].startsWith(QLatin1Char('J')) ||
        !w[2].startsWith(QLatin1Char('P')))
        return false;
    bool a = false, b = false, c = false;
    ExecReport r;
    r.tag = w[0].mid(1).toInt(&a);
    r.line = w[1].mid(1).toULongLong(&b);
    r.perMille = w[2].mid(1).toInt(&c);
    if (!a || !b || !c || r.perMille < 0 || r.perMille > pr::kExecDone)
        return false;
    if (w.size() == 4) {
        if (w[3] == QLatin1String(pr::kExecHeld))
            r.event = ExecReport::Event::Held;
        else if (w[3] == QLatin1String(pr::kExecResumed))
            r.event = ExecReport::Event::Resumed;
        else if (w[3] == QLatin1String(pr::kExecStopped))
            r.event = ExecReport::Event::Stopped;
        else if (w[3] == QLatin1String(pr::kExecAlarm))
            r.event = ExecReport::Event::Alarm;
        else
            return false;
    }
    out = r;
    return true;
}

bool parseMachineMotion(const QStringList& m503Lines, int plannerSlots, MachineMotion& out, QString* missing) {
    MachineMotion m;
    m.plannerSlots = plannerSlots;
    bool column[3] = {false, false, false};
    bool limits = false, settle = false;
    const auto fail = [&](const QString& why) {
        if (missing)
            *missing = why;
        return false;
    };
    for (const QString& line : m503Lines) {
        if (line.startsWith(QLatin1String("echo:M665 C"))) {
            const QStringList w = line.mid(10).split(QLatin1Char(' '), Qt::SkipEmptyParts);
            double c = -1, x = 0, y = 0, h = 0, l = 0, a = 0, b = 0;
            if (!wordValue(w, QStringLiteral("C"), c) || !(c == 0 || c == 1 || c == 2) ||
                !wordValue(w, QStringLiteral("X"), x) || !wordValue(w, QStringLiteral("Y"), y) ||
                !wordValue(w, QStringLiteral("H"), h) || !wordValue(w, QStringLiteral("L"), l))
                return fail(QStringLiteral("malformed report line \"%1\"").arg(line));
            wordValue(w, QStringLiteral("A"), a);
            wordValue(w, QStringLiteral("B"), b);
            portable::Column<float>& k = m.geometry.column[int(c)];
            k.axisX = float(x);
            k.axisY = float(y);
            k.heightMm = float(h);
            k.linkMm = float(l);
            k.minDropMm = float(a);
            k.maxDropMm = float(b);
            column[int(c)] = true;
        } else if (line.startsWith(QLatin1String("echo:" DELTA_PROTOCOL_M_MOTION_LIMITS " "))) {
            const QStringList w = line.mid(11).split(QLatin1Char(' '), Qt::SkipEmptyParts);
            double v = 0, a = 0, j = 0, r = 0;
            if (!wordValue(w, QStringLiteral("V"), v) || !wordValue(w, QStringLiteral("A"), a) ||
                !wordValue(w, QStringLiteral("J"), j) || !wordValue(w, QStringLiteral("R"), r))
                return fail(QStringLiteral("malformed report line \"%1\"").arg(line));
            m.limits = {float(v), float(a), float(j), float(r)};
            limits = true;
        } else if (line.startsWith(QLatin1String("echo:" DELTA_PROTOCOL_M_POSITION_LIMITS " "))) {
            const QStringList w = line.mid(11).split(QLatin1Char(' '), Qt::SkipEmptyParts);
            double ms = 0;
            if (!wordValue(w, QStringLiteral("S"), ms))
                return fail(QStringLiteral("malformed report line \"%1\"").arg(line));
            m.settleS = ms / 1000.0;
            settle = true;
        }
    }
    if (!limits)
        return fail(
            QStringLiteral("no M1105 (speed, acceleration, junction, runner speed) in the firmware's M503 report"));
    for (int c = 0; c < 3; ++c)
        if (!column[c])
            return fail(QStringLiteral("no M665 C%1 (column geometry) in the firmware's M503 report").arg(c));
    if (!settle)
        return fail(QStringLiteral("no M1106 (settle time) in the firmware's M503 report"));
    if (plannerSlots <= 0)
        return fail(QStringLiteral("the firmware's planner size is not known (no ok with its free slots P)"));
    if (const std::string bad = m.invalid(); !bad.empty())
        return fail(QStringLiteral("the firmware reports an unusable %1").arg(QString::fromStdString(bad)));
    out = m;
    return true;
}

bool parseGains(const QString& line, ColumnGains& out) {
    if (!line.startsWith(QLatin1String("echo:M301 ")))
        return false;
    const QStringList w = line.mid(10).split(QLatin1Char(' '), Qt::SkipEmptyParts);
    ColumnGains g;
    double c = 0;
    if (!wordValue(w, QStringLiteral("C"), c) || !wordValue(w, QStringLiteral("P"), g.kp) ||
        !wordValue(w, QStringLiteral("I"), g.ki) || !wordValue(w, QStringLiteral("D"), g.kd))
        return false;
    wordValue(w, QStringLiteral("F"), g.frictionPwm);
    wordValue(w, QStringLiteral("V"), g.feedForward);
    g.column = int(c);
    out = g;
    return true;
}

Result parseCapture(const QStringList& lines, StepCapture& out) {
    StepCapture cap;
    bool begun = false, ended = false;
    int expected = 0;
    std::uint16_t crc = portable::kCrc16Init;
    for (const QString& l : lines) {
        if (!l.startsWith(QLatin1String("CAP:")))
            continue;
        if (l.startsWith(QLatin1String("CAP:BEGIN"))) {
            const QStringList w = l.mid(10).split(QLatin1Char(' '), Qt::SkipEmptyParts);
            double c = 0, n = 0, dt = 0, s = 0;
            if (!wordValue(w, QStringLiteral("C"), c) || !wordValue(w, QStringLiteral("N"), n) ||
                !wordValue(w, QStringLiteral("DT"), dt) || !wordValue(w, QStringLiteral("S"), s))
                return Result::failure(QStringLiteral("malformed capture header: %1").arg(l));
            cap.column = int(c);
            expected = int(n);
            cap.sampleIntervalUs = dt;
            cap.stepCounts = int(s);
            begun = true;
            continue;
        }
        if (l.startsWith(QLatin1String("CAP:END"))) {
            bool ok = false;
            const unsigned want = l.mid(l.indexOf(QLatin1String("CRC")) + 3).toUInt(&ok, 16);
            if (!ok)
                return Result::failure(QStringLiteral("malformed capture trailer: %1").arg(l));
            if (want != crc)
                return Result::failure(QStringLiteral("capture CRC mismatch: the firmware sent %1, the samples give %2")
                                           .arg(want, 4, 16, QLatin1Char('0'))
                                           .arg(crc, 4, 16, QLatin1Char('0')));
            ended = true;
            break;
        }
        if (!begun)
            return Result::failure(QStringLiteral("capture sample before its header"));
        const QByteArray bytes = l.toLatin1();
        crc = portable::crc16Ccitt(bytes.constData(), std::size_t(bytes.size()), crc);
        const QStringList f = l.mid(4).split(QLatin1Char(','));
        if (f.size() != 5)
            return Result::failure(QStringLiteral("malformed capture sample: %1").arg(l));
        CaptureSample s;
        s.index = f[0].toInt();
        s.timeUs = f[1].toLongLong();
        s.setpoint = f[2].toInt();
        s.position = f[3].toInt();
        s.output = f[4].toInt();
        cap.samples.push_back(s);
    }
    if (!begun || !ended)
        return Result::failure(
            QStringLiteral("incomplete capture (%1 of %2 samples)").arg(cap.samples.size()).arg(expected));
    if (int(cap.samples.size()) != expected)
        return Result::failure(
            QStringLiteral("capture has %1 samples, its header says %2").arg(cap.samples.size()).arg(expected));
    out = std::move(cap);
    return Result::success();
}

bool parseAutotune(const QStringList& lines, AutotuneResult& out) {
    AutotuneResult r;
    bool haveK = false, haveG = false;
    for (const QString& l : lines) {
        if (l.startsWith(QLatin1String("echo:autotune suggests M301"))) {
            const QStringList w = l.mid(28).split(QLatin1Char(' '), Qt::SkipEmptyParts);
            haveG = wordValue(w, QStringLiteral("P"), r.kp) && wordValue(w, QStringLiteral("I"), r.ki) &&
                    wordValue(w, QStringLiteral("D"), r.kd);
            r.applied = l.contains(QLatin1String("(applied)"));
        } else if (l.startsWith(QLatin1String("echo:autotune C"))) {
            const QStringList w = l.mid(14).split(QLatin1Char(' '), Qt::SkipEmptyParts);
            double c = 0;
            haveK = wordValue(w, QStringLiteral("C"), c) && wordValue(w, QStringLiteral("Ku:"), r.ku) &&
                    wordValue(w, QStringLiteral("Tu:"), r.tuS);
            wordValue(w, QStringLiteral("amplitude:"), r.amplitudeCounts);
            r.column = int(c);
        }
    }
    if (haveK && haveG)
        out = r;
    return haveK && haveG;
}

bool parseAutotuneSample(const QString& line, AutotuneSample& out) {
    static const QLatin1String kPrefix("echo:autotune sample ");
    if (!line.startsWith(kPrefix))
        return false;
    const QStringList w = line.mid(kPrefix.size()).split(QLatin1Char(' '), Qt::SkipEmptyParts);
    double c = 0, t = 0, p = 0, o = 0;
    if (w.size() != 4 || !wordValue(w, QStringLiteral("C"), c) || !wordValue(w, QStringLiteral("T"), t) ||
        !wordValue(w, QStringLiteral("P"), p) || !wordValue(w, QStringLiteral("O"), o) || c < 0 || c > 2 || t < 0)
        return false;
    out.column = int(c);
    out.timeS = t * 1e-3;
    out.positionCounts = int(p);
    out.output = int(o);
    return true;
}

// ---- session -------------------------------------------------------------------------------------

RobotSession::RobotSession(RobotProfile profile, QObject* parent) : QObject(parent), kinematics_(std::move(profile)) {
    qRegisterMetaType<RobotPosition>();
    qRegisterMetaType<SwitchStates>();
    qRegisterMetaType<AlarmInfo>();
    qRegisterMetaType<ExecReport>();
    qRegisterMetaType<ColumnGains>();
    qRegisterMetaType<StepCapture>();
    qRegisterMetaType<AutotuneResult>();
    qRegisterMetaType<AutotuneSample>();
    qRegisterMetaType<FirmwareInfo>();
    qRegisterMetaType<RobotState>();
    connect(&reconnectTimer_, &QTimer::timeout, this, &RobotSession::tryReconnect);
}

RobotSession::~RobotSession() {
    protocol_.reset();
    transport_.reset();
}

const FirmwareInfo& RobotSession::firmware() const {
    static const FirmwareInfo none;
    return protocol_ ? protocol_->firmware() : none;
}

void RobotSession::setAutoReconnect(int timeoutMs, int intervalMs) {
    reconnectTimeoutMs_ = timeoutMs;
    reconnectIntervalMs_ = std::max(20, intervalMs);
}

Result RobotSession::connectTo(const QString& portId, qint32 baud) {
    if (portId == QLatin1String("sim")) {
#ifdef DELTA_HAVE_SIM_ROBOT
        SimTransport::Options o;
        return connectTransport(std::make_unique<SimTransport>(o));
#else
        return Result::failure(QStringLiteral("the simulated robot is not built into this program"));
#endif
    }
    return connectTransport(std::make_unique<SerialTransport>(portId, baud));
}

Result RobotSession::connectTransport(std::unique_ptr<Transport> transport) {
    if (state_ != RobotState::Disconnected)
        return Result::failure(
            QStringLiteral("already connected (%1): disconnect first").arg(transport_->description()));
    protocol_.reset();
    forgetRobotState();
    transport_ = std::move(transport);
    if (Result r = transport_->open(); !r) {
        transport_.reset();
        return r;
    }
    protocol_ = std::make_unique<LineProtocol>(transport_.get(), protocolOptions_);
    LineProtocol* p = protocol_.get();
    connect(p, &LineProtocol::ready, this, &RobotSession::onReady);
    connect(p, &LineProtocol::failed, this, [this](const QString& why) {
        transport_->close();
        setState(RobotState::Disconnected);
        emit connectionFailed(why);
    });
    connect(p, &LineProtocol::received, this, &RobotSession::onReceived);
    connect(p, &LineProtocol::replied, this, &RobotSession::onReplied);
    connect(p, &LineProtocol::consoleLine, this, &RobotSession::consoleLine);
    connect(p, &LineProtocol::busy, this, &RobotSession::busy);
    connect(p, &LineProtocol::alarm, this, [this](const QString& code, const QString& text) {
        if (state_ != RobotState::Alarm)
            stateBeforeAlarm_ = state_;
        alarm_ = {code, text};
        setState(RobotState::Alarm);
        emit alarmRaised(alarm_);
    });
    connect(p, &LineProtocol::firmwareRestarted, this, [this] {
        forgetRobotState();
        homed_ = Homed::No;
        resuming_ = false;
        setState(RobotState::Connecting);
        emit firmwareRestarted();
        protocol_->begin();
    });
    connect(p, &LineProtocol::linkDead, this, [this](const QString& why) {
        transport_->close();
        onLinkLost(why);
    });
    connect(transport_.get(), &Transport::linkLost, this, &RobotSession::onLinkLost);
    connect(p, &LineProtocol::confirmed, this, [this] { lossStreak_ = false; });
    connect(p, &LineProtocol::replied, this, [this] { lossStreak_ = false; });
    lossStreak_ = false;
    setState(RobotState::Connecting);
    protocol_->begin();
    return Result::success();
}

// What the last robot (or the board before its reset) reported no longer holds.
void RobotSession::forgetRobotState() {
    position_ = {};
    positionKnown_ = countsKnown_ = false;
    homed_ = Homed::Unknown;
    switches_ = {};
    dialect_ = {};
    settingsAtConnect_.reset();
    alarm_ = {};
    machineMotion_.reset();
    machineMotionWhy_ = QStringLiteral("not connected");
    machineMotionPending_ = false;
}

void RobotSession::readMachineMotion() {
    if (!protocol_ || !dialect_.known()) {
        machineMotion_.reset();
        machineMotionWhy_ = QStringLiteral("the firmware does not report its motion limits (not DeltaStudio firmware)");
        emit machineMotionChanged();
        return;
    }
    const bool ours = dialect_.kind() == DialectKind::DeltaStudio;
    machineMotionPending_ = ours;
    machineMotionWhy_ = ours ? QStringLiteral("the firmware's motion limits are being read")
                             : QStringLiteral("the firmware does not report its motion limits (not DeltaStudio "
                                              "firmware: a %1)")
                                   .arg(dialect_.name());
    if (!ours)
        emit machineMotionChanged();
    send(RobotOperation::Query, QStringLiteral("M503"), [this, ours](const CommandReply& r) {
        if (r.accepted) {
            settingsAtConnect_ = r.lines;
            emit settingsAtConnectRead(r.lines);
        } else {
            settingsAtConnect_.reset();
        }
        if (!ours)
            return;
        machineMotionPending_ = false;
        if (r.accepted) {
            takeMachineMotion(r.lines);
        } else {
            machineMotion_.reset();
            machineMotionWhy_ =
                QStringLiteral("the firmware's motion limits could not be read (M503: %1)").arg(r.error);
            emit machineMotionChanged();
        }
    });
}

void RobotSession::takeMachineMotion(const QStringList& m503Lines) {
    MachineMotion m;
    QString why;
    if (parseMachineMotion(m503Lines, protocol_ ? protocol_->plannerSlots() : -1, m, &why)) {
        machineMotion_ = m;
        machineMotionWhy_.clear();
    } else {
        machineMotion_.reset();
        machineMotionWhy_ = why;
    }
    emit machineMotionChanged();
}

Result RobotSession::disconnectFromRobot(int restoreTimeoutMs) {
    reconnectTimer_.stop();
    Result restored = Result::success();
    if (protocol_ && protocol_->state() == LineProtocol::State::Ready && transport_ && transport_->isOpen())
        restored = restoreFirmwareDefaults(restoreTimeoutMs);
    if (transport_)
        transport_->close();
    protocol_.reset();
    pending_.clear();
    if (state_ != RobotState::Disconnected) {
        setState(RobotState::Disconnected);
        emit disconnected(QStringLiteral("disconnected"));
    }
    return restored;
}

Result RobotSession::restoreFirmwareDefaults(int timeoutMs) {
    if (!protocol_ || protocol_->state() != LineProtocol::State::Ready)
        return Result::failure(QStringLiteral("cannot restore the firmware's defaults: not connected"));
    const FirmwareInfo& f = protocol_->firmware();
    QStringList commands;
    if (f.jobLineCount)
        commands << QStringLiteral(DELTA_PROTOCOL_M_JOB_LINE_COUNT " S0"); // first: the lines below are no job's
    if (f.haltOnRefusal)
        commands << QStringLiteral(DELTA_PROTOCOL_M_HALT_ON_REFUSAL
                                   " S0"); // before the rest: a halted firmware skips them
    if (f.autoreportPos)
        commands << QStringLiteral("M154 S0");
    if (protocol_->crcActive())
        commands << QStringLiteral(DELTA_PROTOCOL_M_STRONG_FRAMING " S0"); // last: its ok is the last framed line
    if (commands.isEmpty())
        return Result::success(QStringLiteral("nothing to restore (plain framing, no auto-report)"));
    QEventLoop loop;
    QTimer timer;
    timer.setSingleShot(true);
    connect(&timer, &QTimer::timeout, &loop, &QEventLoop::quit);
    int left = int(commands.size());
    QStringList failed;
    std::vector<quint64> ids;
    for (const QString& c : commands) {
        const quint64 id = send(RobotOperation::Query, c, [&, c](const CommandReply& r) {
            if (!r.accepted)
                failed << QStringLiteral("%1 (%2)").arg(c, r.error);
            if (--left == 0)
                loop.quit();
        });
        if (id == 0) {
            failed << c;
            --left;
        }
        ids.push_back(id);
    }
    if (left > 0) {
        timer.start(timeoutMs);
        loop.exec(QEventLoop::ExcludeUserInputEvents);
    }
    // A reply still due would call into this frame's loop: forget the callbacks.
    for (quint64 id : ids)
        pending_.erase(id);
    if (left > 0)
        failed << QStringLiteral("no reply within %1 s").arg(timeoutMs / 1000.0);
    if (!failed.isEmpty())
        return Result::failure(QStringLiteral("could not restore the firmware's defaults (%1): %2; a plain sender may "
                                              "get 'CRC framing required' until the board is reset")
                                   .arg(commands.join(QStringLiteral(", ")), failed.join(QStringLiteral("; "))));
    return Result::success(QStringLiteral("firmware restored: %1").arg(commands.join(QStringLiteral(", "))));
}

void RobotSession::onLinkLost(const QString& reason) {
    if (protocol_)
        protocol_->suspend();
    if (reconnectTimeoutMs_ > 0 && state_ != RobotState::Disconnected) {
        // The time counts from the first loss until a line gets through again: a link that opens
        // but never answers (every reply unreadable) is given up, not reopened for ever.
        if (!lossStreak_) {
            lossStreak_ = true;
            reconnectClock_.start();
        } else if (reconnectClock_.elapsed() > reconnectTimeoutMs_) {
            reconnectTimer_.stop();
            pending_.clear();
            setState(RobotState::Disconnected);
            emit disconnected(QStringLiteral("link lost again, and no line got through for %1 s since it was first "
                                             "lost: %2")
                                  .arg(reconnectClock_.elapsed() / 1000.0, 0, 'f', 1)
                                  .arg(reason));
            return;
        }
        emit linkInterrupted(reason);
        reconnectTimer_.start(reconnectIntervalMs_);
        return;
    }
    pending_.clear();
    setState(RobotState::Disconnected);
    emit disconnected(reason);
}

void RobotSession::tryReconnect() {
    if (!transport_)
        return;
    const Result r = transport_->open();
    if (r) {
        reconnectTimer_.stop();
        resuming_ = true;
        protocol_->resume();
        return;
    }
    if (reconnectClock_.elapsed() > reconnectTimeoutMs_) {
        reconnectTimer_.stop();
        pending_.clear();
        setState(RobotState::Disconnected);
        emit disconnected(QStringLiteral("link lost and not back within %1 s: %2")
                              .arg(reconnectTimeoutMs_ / 1000.0)
                              .arg(r.message()));
    }
}

void RobotSession::onReady() {
    if (resuming_) {
        resuming_ = false;
        emit linkResumed();
        return;
    }
    const FirmwareInfo& f = protocol_->firmware();
    dialect_ = Dialect::fromFirmware(f);
    if (!dialect_.known()) {
        // Something answers G-code, but nothing says what it is: driving it would be a guess.
        const QString why = QStringLiteral("the device on %1 runs \"%2\", which DeltaStudio does not know how to "
                                           "drive (DeltaStudio or Marlin firmware expected)")
                                .arg(transport_->description(), f.firmwareName);
        transport_->close();
        protocol_.reset();
        pending_.clear();
        setState(RobotState::Disconnected);
        emit connectionFailed(why);
        return;
    }
    // A firmware that does not say whether it is homed (a Marlin, which may even move before homing)
    // is not homed for us until we home it.
    if (!dialect_.reportsHomed())
        homed_ = Homed::No;
    setState(RobotState::Idle);
    emit connected(protocol_->firmware());
    send(RobotOperation::Query, QStringLiteral("M114"));
    send(RobotOperation::Query, QStringLiteral("M119"));
    readMachineMotion(); // after oks with nothing queued: their P is the planner's size
    if (protocol_->firmware().autoreportPos)
        send(RobotOperation::Query, QStringLiteral("M154 S1"));
}

void RobotSession::setState(RobotState s) {
    if (s == state_)
        return;
    if (s == RobotState::Disconnected)
        forgetRobotState();
    state_ = s;
    emit stateChanged(s);
}

void RobotSession::onReceived(const QString& line) {
    if (line.startsWith(QLatin1String(portable::protocol::kTracePrefix))) {
        emit traceReceived(line);
        return;
    }
    if (line == QLatin1String(portable::protocol::kHeld)) {
        if (state_ == RobotState::Pausing)
            setState(RobotState::Paused);
        emit motionHeld();
        return;
    }
    if (line == QLatin1String(portable::protocol::kResumed)) {
        if (state_ == RobotState::Pausing || state_ == RobotState::Paused)
            setState(RobotState::Running);
        emit motionResumed();
        return;
    }
    ExecReport x;
    if (parseExecReport(line, x)) {
        emit executionReported(x);
        return;
    }
    RobotPosition p;
    if (dialect_.parsePosition(line, p)) {
        if (dialect_.reportsHomed()) {
            homed_ = p.cartesianKnown ? Homed::Yes : Homed::No; // our firmware reports X:? exactly while not homed
        } else if (homed_ != Homed::Yes) {
            p.cartesianKnown = false; // a Marlin prints a position it does not know: unknown until we homed it
        }
        position_ = p;
        countsKnown_ = true;
        positionKnown_ = p.cartesianKnown;
        emit positionChanged(p);
        return;
    }
    if (line.startsWith(QLatin1String(portable::protocol::kAlarmStanding))) {
        const QString rest = line.mid(int(qstrlen(portable::protocol::kAlarmStanding)));
        const AlarmInfo a{rest.section(QLatin1Char(' '), 0, 0), rest.section(QLatin1Char(' '), 1)};
        if (state_ != RobotState::Alarm && state_ != RobotState::Disconnected && state_ != RobotState::Connecting) {
            stateBeforeAlarm_ = RobotState::Idle;
            alarm_ = a;
            setState(RobotState::Alarm);
            emit alarmRaised(a);
        }
        return;
    }
    ColumnGains g;
    if (parseGains(line, g)) {
        emit gainsReported(g);
        return;
    }
    AutotuneSample s;
    if (parseAutotuneSample(line, s))
        emit autotuneSampled(s);
}

void RobotSession::onReplied(const CommandReply& reply) {
    auto it = pending_.find(reply.id);
    if (it == pending_.end())
        return;
    Pending p = std::move(it->second);
    pending_.erase(it);
    // M119's switch lines come before its ok (whoever sent it, a console too).
    if (reply.accepted && p.command.section(QLatin1Char(' '), 0, 0).toUpper() == QLatin1String("M119")) {
        SwitchStates sw;
        if (dialect_.parseSwitches(reply.lines, sw)) {
            switches_ = sw;
            emit switchesChanged(switches_);
        }
    }
    if (!reply.accepted) {
        if (reply.error.contains(QLatin1String("not homed")))
            homed_ = Homed::No;
        if (reply.error != QLatin1String("cancelled"))
            emit commandFailed(p.command, reply.error, p.op);
    }
    if (p.done)
        p.done(reply);
}

Result RobotSession::requestJobLineCount(std::function<void(const JobLineCount&, const QString& error)> done) {
    if (!protocol_ || protocol_->state() != LineProtocol::State::Ready)
        return Result::failure(QStringLiteral("cannot read the job line count: not connected"), Failure::Refused);
    if (Result r = needFeature(RobotOperation::JobLineCount, "read the job line count"); !r)
        return r;
    if (!protocol_->firmware().jobLineCount)
        return Result::failure(QStringLiteral("cannot read the job line count: the firmware has no Cap:JOB_LINE_COUNT"),
                               Failure::Refused);
    send(RobotOperation::JobLineCount, QStringLiteral(DELTA_PROTOCOL_M_JOB_LINE_COUNT), [done](const CommandReply& r) {
        JobLineCount j;
        if (!r.accepted) {
            done(j, r.error);
            return;
        }
        for (const QString& l : r.lines)
            if (parseJobLineCount(l, j)) {
                done(j, {});
                return;
            }
        done(j, QStringLiteral("M1108 gave no count (lines: %1)").arg(r.lines.join(QStringLiteral(" | "))));
    });
    return Result::success();
}

quint64 RobotSession::sendTracked(const QString& command, std::function<void(const CommandReply&)> done, double runS) {
    return send(RobotOperation::Job, command, std::move(done), runS);
}

quint64 RobotSession::send(RobotOperation op, const QString& command, std::function<void(const CommandReply&)> done,
                           double runS) {
    if (!protocol_)
        return 0;
    const quint64 id = protocol_->send(command, runS);
    if (id == 0)
        return 0;
    // A command that may change what the firmware plans with: read it again once it is taken.
    const QString word = command.section(QLatin1Char(' '), 0, 0).toUpper();
    if (word == QLatin1String(DELTA_PROTOCOL_M_MOTION_LIMITS) ||
        word == QLatin1String(DELTA_PROTOCOL_M_POSITION_LIMITS) || word == QLatin1String("M665") ||
        word == QLatin1String("M501") || word == QLatin1String("M502")) {
        machineMotion_.reset();
        machineMotionWhy_ = QStringLiteral("the firmware's motion limits are being read again after %1").arg(word);
        machineMotionPending_ = true;
        done = [this, next = std::move(done)](const CommandReply& r) {
            if (next)
                next(r);
            readMachineMotion();
        };
    }
    pending_[id] = {op, command, std::move(done)};
    return id;
}

bool RobotSession::settled() const {
    return state_ == RobotState::Idle && protocol_ && protocol_->isIdle();
}

// ---- refusals ------------------------------------------------------------------------------------

Result RobotSession::needState(std::initializer_list<RobotState> allowed, const char* what) const {
    for (RobotState s : allowed)
        if (s == state_)
            return Result::success();
    QString why;
    switch (state_) {
    case RobotState::Disconnected:
        why = QStringLiteral("not connected");
        break;
    case RobotState::Connecting:
        why = QStringLiteral("still connecting");
        break;
    case RobotState::Homing:
        why = QStringLiteral("the robot is homing");
        break;
    case RobotState::Jogging:
        why = QStringLiteral("the robot is moving");
        break;
    case RobotState::Running:
        why = QStringLiteral("a job is running");
        break;
    case RobotState::Pausing:
    case RobotState::Paused:
        why = QStringLiteral("a job is paused (the firmware runs no command while it holds: resume or abort it first)");
        break;
    case RobotState::Alarm:
        why = QStringLiteral("the robot is in alarm (clear it first)");
        break;
    case RobotState::Idle:
        why = QStringLiteral("the robot is idle");
        break;
    }
    return Result::failure(QStringLiteral("cannot %1: %2").arg(QLatin1String(what), why), Failure::Refused);
}

Result RobotSession::needIdle(const char* what) const {
    return needState({RobotState::Idle}, what);
}

Result RobotSession::needFeature(RobotOperation op, const char* what) const {
    if (const QString lack = dialect_.lacks(op); !lack.isEmpty())
        return Result::failure(QStringLiteral("cannot %1: %2; nothing sent").arg(QLatin1String(what), lack),
                               Failure::Refused);
    return Result::success();
}

QString RobotSession::workspaceRefusal(const Eigen::Vector3d& target) const {
    const ReachCheck c = kinematics_.check(target);
    if (!c.ok())
        return QStringLiteral("(%1, %2, %3) is outside the workspace: %4")
            .arg(fmt(target.x()), fmt(target.y()), fmt(target.z()), QString::fromStdString(c.message));
    if (positionKnown_) {
        const Eigen::Vector3d from(position_.xMm, position_.yMm, position_.zMm);
        if (kinematics_.check(from).ok()) {
            const SegmentCheck s = kinematics_.checkSegment(from, target);
            if (!s.ok)
                return QStringLiteral("the straight line to (%1, %2, %3) leaves the workspace: %4")
                    .arg(fmt(target.x()), fmt(target.y()), fmt(target.z()), QString::fromStdString(s.message));
        }
    }
    return {};
}

QString RobotSession::fmt(double v) const {
    return QString::fromStdString(formatNumber(v, 3));
}

void RobotSession::finishMotion(const CommandReply&, RobotOperation op) {
    const auto idle = [this] {
        if (state_ == RobotState::Homing || state_ == RobotState::Jogging)
            setState(RobotState::Idle);
    };
    // Idle only once a fresh position report is in (its X: line comes before its ok): a jog or a
    // move right after, above all after homing, is checked from where the robot is now.
    if (state_ != RobotState::Disconnected && dialect_.known() &&
        send(op, QStringLiteral("M114"), [idle](const CommandReply&) { idle(); }) != 0)
        return;
    idle();
}

// ---- commands ------------------------------------------------------------------------------------

Result RobotSession::home() {
    if (Result r = needIdle("home"); !r)
        return r;
    setState(RobotState::Homing);
    send(RobotOperation::Home, QStringLiteral("G28"), [this](const CommandReply& r) {
        if (r.accepted)
            homed_ = Homed::Yes;
        finishMotion(r, RobotOperation::Home);
    });
    return Result::success();
}

Result RobotSession::jogBy(double dx, double dy, double dz, double feedMmPerS) {
    if (Result r = needIdle("jog"); !r)
        return r;
    if (!(feedMmPerS > 0))
        return Result::failure(QStringLiteral("cannot jog: the feed must be positive (mm/s)"), Failure::BadArgument);
    if (homed_ == Homed::No)
        return Result::failure(QStringLiteral("cannot jog: not homed (home first)"), Failure::Refused);
    if (positionKnown_) {
        const Eigen::Vector3d target(position_.xMm + dx, position_.yMm + dy, position_.zMm + dz);
        if (const QString why = workspaceRefusal(target); !why.isEmpty())
            return Result::failure(QStringLiteral("cannot jog: ") + why, Failure::OutsideWorkspace);
    }
    setState(RobotState::Jogging);
    send(RobotOperation::Jog, QStringLiteral("G91"));
    send(RobotOperation::Jog,
         QStringLiteral("G1 X%1 Y%2 Z%3 F%4").arg(fmt(dx), fmt(dy), fmt(dz), fmt(feedMmPerS * 60)));
    send(RobotOperation::Jog, QStringLiteral("G90"));
    send(RobotOperation::Jog, QStringLiteral("M400"),
         [this](const CommandReply& r) { finishMotion(r, RobotOperation::Jog); });
    return Result::success();
}

Result RobotSession::jogStart(double dirX, double dirY, double dirZ, double feedMmPerS) {
    if (Result r = needIdle("jog"); !r)
        return r;
    const Eigen::Vector3d dir(dirX, dirY, dirZ);
    if (!(dir.norm() > 0) || !(feedMmPerS > 0))
        return Result::failure(QStringLiteral("cannot jog: give a direction and a positive feed"),
                               Failure::BadArgument);
    if (!positionKnown_ || homed_ == Homed::No)
        return Result::failure(QStringLiteral("cannot jog continuously: the position is not known (home first)"),
                               Failure::Refused);
    // As far as the workspace allows in this direction, less a margin; the release cancels it.
    const Eigen::Vector3d from(position_.xMm, position_.yMm, position_.zMm);
    const Eigen::Vector3d u = dir.normalized();
    constexpr double kReachMm = 2000, kMarginMm = 0.5;
    const SegmentCheck s = kinematics_.checkSegment(from, from + u * kReachMm);
    const double distance = (s.ok ? kReachMm : s.t * kReachMm) - kMarginMm;
    if (distance < 0.1)
        return Result::failure(QStringLiteral("cannot jog: at the edge of the workspace in that direction"),
                               Failure::OutsideWorkspace);
    const Eigen::Vector3d d = u * distance;
    setState(RobotState::Jogging);
    send(RobotOperation::Jog, QStringLiteral("G91"));
    send(RobotOperation::Jog,
         QStringLiteral("G1 X%1 Y%2 Z%3 F%4").arg(fmt(d.x()), fmt(d.y()), fmt(d.z()), fmt(feedMmPerS * 60)));
    send(RobotOperation::Jog, QStringLiteral("G90"));
    send(RobotOperation::Jog, QStringLiteral("M400"),
         [this](const CommandReply& r) { finishMotion(r, RobotOperation::Jog); });
    return Result::success();
}

Result RobotSession::jogStop() {
    if (state_ != RobotState::Jogging)
        return Result::failure(QStringLiteral("cannot stop a jog: not jogging"), Failure::Refused);
    protocol_->emergency(Emergency::JogCancel, true);
    // The cancel flushes the firmware's queue, possibly the G90 after the move: restore it.
    send(RobotOperation::Jog, QStringLiteral("G90"));
    send(RobotOperation::Jog, QStringLiteral("M400"),
         [this](const CommandReply& r) { finishMotion(r, RobotOperation::Jog); });
    return Result::success();
}

Result RobotSession::jogRunner(int column, double dMm, double feedMmPerS) {
    if (Result r = needIdle("jog a runner"); !r)
        return r;
    if (Result r = needFeature(RobotOperation::RunnerJog, "jog a runner"); !r)
        return r;
    if (column < 0 || column > 2)
        return Result::failure(
            QStringLiteral("cannot jog a runner: column %1 does not exist (0..2 = A..C)").arg(column),
            Failure::BadArgument);
    if (!(feedMmPerS > 0))
        return Result::failure(QStringLiteral("cannot jog a runner: the feed must be positive"), Failure::BadArgument);
    setState(RobotState::Jogging);
    send(RobotOperation::RunnerJog,
         QStringLiteral(DELTA_PROTOCOL_M_JOG " C%1 D%2 F%3").arg(column).arg(fmt(dMm), fmt(feedMmPerS * 60)),
         [this](const CommandReply& r) { finishMotion(r, RobotOperation::RunnerJog); });
    return Result::success();
}

Result RobotSession::moveTo(double x, double y, double z, double feedMmPerS) {
    if (Result r = needIdle("move"); !r)
        return r;
    if (!(feedMmPerS > 0))
        return Result::failure(QStringLiteral("cannot move: the feed must be positive (mm/s)"), Failure::BadArgument);
    // A target outside the workspace is refused as such, homed or not (the straight line is checked once homed).
    if (const QString why = workspaceRefusal({x, y, z}); !why.isEmpty())
        return Result::failure(QStringLiteral("cannot move: ") + why, Failure::OutsideWorkspace);
    if (homed_ == Homed::No)
        return Result::failure(QStringLiteral("cannot move: not homed (home first)"), Failure::Refused);
    setState(RobotState::Jogging);
    send(RobotOperation::Move, QStringLiteral("G90"));
    send(RobotOperation::Move, QStringLiteral("G1 X%1 Y%2 Z%3 F%4").arg(fmt(x), fmt(y), fmt(z), fmt(feedMmPerS * 60)));
    send(RobotOperation::Move, QStringLiteral("M400"),
         [this](const CommandReply& r) { finishMotion(r, RobotOperation::Move); });
    return Result::success();
}

Result RobotSession::checkGripperAngle(double angleDeg) {
    constexpr double kMaxDeg = portable::rules::kServoMaxDeg;
    if (!(angleDeg >= 0 && angleDeg <= kMaxDeg))
        return Result::failure(
            QStringLiteral("cannot move the gripper: %1° is outside 0..%2°").arg(angleDeg).arg(kMaxDeg),
            Failure::BadArgument);
    return Result::success();
}

Result RobotSession::gripper(double angleDeg) {
    if (Result r = checkGripperAngle(angleDeg); !r)
        return r;
    if (Result r = needState({RobotState::Idle}, "move the gripper"); !r)
        return r;
    if (Result r = needFeature(RobotOperation::Gripper, "move the gripper"); !r)
        return r;
    send(RobotOperation::Gripper, QStringLiteral("M280 P0 S%1").arg(fmt(angleDeg)));
    return Result::success();
}

Result RobotSession::requestPosition() {
    if (Result r = needState({RobotState::Idle, RobotState::Homing, RobotState::Jogging, RobotState::Pausing,
                              RobotState::Paused, RobotState::Alarm},
                             "ask for the position");
        !r)
        return r;
    send(RobotOperation::Query, QStringLiteral("M114"));
    return Result::success();
}

Result RobotSession::requestSwitches() {
    if (Result r = needState({RobotState::Idle, RobotState::Alarm}, "read the switches"); !r)
        return r;
    send(RobotOperation::Query, QStringLiteral("M119"));
    return Result::success();
}

Result RobotSession::requestGains(int column) {
    if (Result r = needState({RobotState::Idle, RobotState::Alarm}, "read the gains"); !r)
        return r;
    if (Result r = needFeature(RobotOperation::ReadGains, "read the gains"); !r)
        return r;
    if (column < 0 || column > 2)
        return Result::failure(QStringLiteral("cannot read the gains: column %1 does not exist (0..2)").arg(column),
                               Failure::BadArgument);
    send(RobotOperation::ReadGains, QStringLiteral("M301 C%1").arg(column));
    return Result::success();
}

Result RobotSession::setGains(const ColumnGains& g) {
    if (Result r = needState({RobotState::Idle}, "set the gains"); !r)
        return r;
    if (Result r = needFeature(RobotOperation::SetGains, "set the gains"); !r)
        return r;
    if (g.column < 0 || g.column > 2)
        return Result::failure(QStringLiteral("cannot set the gains: column %1 does not exist (0..2)").arg(g.column),
                               Failure::BadArgument);
    for (double v : {g.kp, g.ki, g.kd, g.frictionPwm})
        if (!(v >= 0 && v <= 10000))
            return Result::failure(QStringLiteral("cannot set the gains: %1 is outside 0..10000").arg(v),
                                   Failure::BadArgument);
    send(RobotOperation::SetGains, QStringLiteral("M301 C%1 P%2 I%3 D%4 F%5")
                                       .arg(g.column)
                                       .arg(QString::number(g.kp, 'f', 4), QString::number(g.ki, 'f', 4),
                                            QString::number(g.kd, 'f', 4), QString::number(g.frictionPwm, 'f', 2)));
    send(RobotOperation::ReadGains, QStringLiteral("M301 C%1").arg(g.column));
    return Result::success();
}

Result RobotSession::captureStep(int column, int stepCounts, int durationMs, int decimation) {
    if (Result r = needIdle("capture a step response"); !r)
        return r;
    if (Result r = needFeature(RobotOperation::StepCapture, "capture a step response"); !r)
        return r;
    if (!protocol_->firmware().stepCapture)
        return Result::failure(QStringLiteral("cannot capture a step response: the firmware has no Cap:STEP_CAPTURE"),
                               Failure::Refused);
    if (column < 0 || column > 2)
        return Result::failure(QStringLiteral("cannot capture: column %1 does not exist (0..2)").arg(column),
                               Failure::BadArgument);
    if (durationMs <= 0 || decimation <= 0)
        return Result::failure(QStringLiteral("cannot capture: duration and decimation must be positive"),
                               Failure::BadArgument);
    setState(RobotState::Jogging);
    send(RobotOperation::StepCapture,
         QStringLiteral(DELTA_PROTOCOL_M_STEP_CAPTURE " C%1 S%2 T%3 R%4")
             .arg(column)
             .arg(stepCounts)
             .arg(durationMs)
             .arg(decimation),
         [this](const CommandReply& r) {
             finishMotion(r, RobotOperation::StepCapture);
             if (!r.accepted) {
                 emit captureFailed(r.error);
                 return;
             }
             StepCapture cap;
             if (Result p = parseCapture(r.lines, cap); !p)
                 emit captureFailed(p.message());
             else
                 emit stepCaptured(cap);
         });
    return Result::success();
}

Result RobotSession::autotune(int column, int relayPwm, int hysteresisCounts, int cycles, bool apply) {
    if (Result r = needIdle("autotune"); !r)
        return r;
    if (Result r = needFeature(RobotOperation::Autotune, "autotune"); !r)
        return r;
    if (!protocol_->firmware().autotune)
        return Result::failure(QStringLiteral("cannot autotune: the firmware has no Cap:AUTOTUNE"), Failure::Refused);
    if (column < 0 || column > 2)
        return Result::failure(QStringLiteral("cannot autotune: column %1 does not exist (0..2)").arg(column),
                               Failure::BadArgument);
    setState(RobotState::Jogging);
    // Live relay samples every 20 ms (50 Hz, about 40 bytes each: 17 % of 115200 baud) where the
    // firmware has them.
    const bool samples = protocol_->firmware().autotuneSamples;
    send(RobotOperation::Autotune,
         QStringLiteral("M303 C%1 S%2 H%3 N%4%5%6")
             .arg(column)
             .arg(relayPwm)
             .arg(hysteresisCounts)
             .arg(cycles)
             .arg(apply ? QStringLiteral(" U1") : QString())
             .arg(samples ? QStringLiteral(" R20") : QString()),
         [this](const CommandReply& r) {
             finishMotion(r, RobotOperation::Autotune);
             AutotuneResult a;
             if (r.accepted && parseAutotune(r.lines, a))
                 emit autotuneFinished(a);
             else if (r.accepted)
                 emit commandFailed(QStringLiteral("M303"), QStringLiteral("autotune reported no result"),
                                    RobotOperation::Autotune);
         });
    return Result::success();
}

Result RobotSession::requestSettings() {
    if (Result r = needState({RobotState::Idle, RobotState::Alarm}, "read the settings"); !r)
        return r;
    send(RobotOperation::ReadSettings, QStringLiteral("M503"), [this](const CommandReply& r) {
        if (r.accepted) {
            if (protocol_ && protocol_->firmware().isDeltaStudio())
                takeMachineMotion(r.lines);
            emit settingsReported(r.lines);
        }
    });
    return Result::success();
}

Result RobotSession::storeSettings() {
    if (Result r = needIdle("store the settings"); !r)
        return r;
    send(RobotOperation::StoreSettings, QStringLiteral("M500"));
    return Result::success();
}

Result RobotSession::loadSettings() {
    if (Result r = needIdle("load the settings"); !r)
        return r;
    send(RobotOperation::LoadSettings, QStringLiteral("M501"));
    return Result::success();
}

Result RobotSession::factoryResetSettings() {
    if (Result r = needIdle("reset the settings"); !r)
        return r;
    send(RobotOperation::ResetSettings, QStringLiteral("M502"));
    return Result::success();
}

Result RobotSession::setColumnGeometry(int column, double axisXMm, double axisYMm, double heightMm, double linkMm,
                                       double countsPerMm) {
    if (Result r = needIdle("set the geometry"); !r)
        return r;
    if (Result r = needFeature(RobotOperation::Geometry, "set the geometry"); !r)
        return r;
    if (column < 0 || column > 2)
        return Result::failure(QStringLiteral("cannot set the geometry: column %1 does not exist (0..2)").arg(column),
                               Failure::BadArgument);
    if (!(heightMm > 0 && linkMm > 0 && countsPerMm > 0))
        return Result::failure(
            QStringLiteral("cannot set the geometry: height, link and counts per mm must be positive"),
            Failure::BadArgument);
    send(RobotOperation::Geometry,
         QStringLiteral("M665 C%1 X%2 Y%3 H%4 L%5 K%6")
             .arg(column)
             .arg(fmt(axisXMm), fmt(axisYMm), fmt(heightMm), fmt(linkMm), QString::number(countsPerMm, 'f', 4)));
    return Result::success();
}

Result RobotSession::clearAlarm() {
    if (state_ != RobotState::Alarm)
        return Result::failure(QStringLiteral("cannot clear an alarm: there is none"), Failure::Refused);
    send(RobotOperation::ClearAlarm, QStringLiteral("M999"), [this](const CommandReply& r) {
        if (!r.accepted)
            return;
        homed_ = Homed::Unknown;
        alarm_ = {};
        setState(RobotState::Idle);
        emit alarmCleared();
        send(RobotOperation::ClearAlarm, QStringLiteral("M114"));
    });
    return Result::success();
}

Result RobotSession::emergencyStop() {
    if (!protocol_ || state_ == RobotState::Disconnected)
        return Result::failure(QStringLiteral("cannot stop: not connected"), Failure::Refused);
    protocol_->emergency(Emergency::Stop, true);
    return Result::success();
}

Result RobotSession::quickStop() {
    if (!protocol_ || state_ == RobotState::Disconnected)
        return Result::failure(QStringLiteral("cannot stop: not connected"), Failure::Refused);
    protocol_->emergency(Emergency::QuickStop, true);
    return Result::success();
}

Result RobotSession::sendRaw(const QString& line) {
    if (Result r =
            needState({RobotState::Idle, RobotState::Alarm, RobotState::Jogging, RobotState::Homing}, "send a command");
        !r)
        return r;
    const QString cmd = QString::fromStdString(cleanCommand(line.toStdString()));
    if (cmd.isEmpty())
        return Result::failure(QStringLiteral("nothing to send (empty or comment only)"), Failure::BadArgument);
    if (send(RobotOperation::Console, cmd) == 0)
        return Result::failure(QStringLiteral("cannot send \"%1\": %2").arg(cmd, protocol_->lastRefusal()));
    return Result::success();
}

Result RobotSession::beginJob() {
    if (Result r = needIdle("start a job"); !r)
        return r;
    setState(RobotState::Running);
    return Result::success();
}

Result RobotSession::pauseJob() {
    if (state_ != RobotState::Running)
        return Result::failure(QStringLiteral("cannot pause: no job is running"), Failure::Refused);
    if (!protocol_->firmware().feedHold)
        return Result::failure(
            QStringLiteral("cannot pause: the firmware has no feed hold (Cap:FEED_HOLD); abort stops it"),
            Failure::Refused);
    protocol_->emergency(Emergency::FeedHold, false);
    setState(RobotState::Pausing);
    return Result::success();
}

Result RobotSession::resumeJob() {
    if (state_ != RobotState::Pausing && state_ != RobotState::Paused)
        return Result::failure(QStringLiteral("cannot resume: no job is paused"), Failure::Refused);
    protocol_->emergency(Emergency::Resume, false);
    return Result::success();
}

void RobotSession::endJob() {
    if (state_ == RobotState::Running || state_ == RobotState::Pausing || state_ == RobotState::Paused)
        setState(RobotState::Idle);
}

} // namespace delta::device
