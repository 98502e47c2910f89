// The firmware's trace recorded for one session (trace_recorder.h).
#include "device/trace_recorder.h"

#include "core/portable/protocol.h"
#include "device/robot_session.h"

#include <algorithm>
#include <cmath>

namespace delta::device {

namespace {

namespace pr = portable::protocol;

const QString kTraceWord = QStringLiteral(DELTA_PROTOCOL_M_TRACE);
// The firmware's answer before the ok of M1109 S<hz>: "echo:M1109 P<period ms>".
const QString kPeriodEcho = QLatin1String(pr::kTracePeriodReply);

double periodFrom(const QStringList& lines) {
    for (const QString& l : lines) {
        if (!l.startsWith(kPeriodEcho))
            continue;
        bool ok = false;
        const double p = l.mid(kPeriodEcho.size()).trimmed().toDouble(&ok);
        if (ok && std::isfinite(p) && p > 0)
            return p;
    }
    return 0;
}

} // namespace

TraceRecorder::TraceRecorder(RobotSession* session, QObject* parent) : QObject(parent), session_(session) {
    connect(session_, &RobotSession::traceReceived, this, &TraceRecorder::take);
}

bool TraceRecorder::supported(const FirmwareInfo& info) {
    return info.trace;
}

int TraceRecorder::maxHz() {
    return pr::kTraceMaxHz;
}

int TraceRecorder::maxHz(const FirmwareInfo& info) {
    return info.traceMaxHz > 0 ? std::min(info.traceMaxHz, maxHz()) : maxHz();
}

int TraceRecorder::defaultHz(const FirmwareInfo& info, int preferred) {
    return std::min(preferred, maxHz(info));
}

Result TraceRecorder::start(int hz, std::function<void(const QString&)> done) {
    if (!session_->protocol() || session_->protocol()->state() != LineProtocol::State::Ready)
        return Result::failure(QStringLiteral("cannot trace: not connected"), Failure::Refused);
    if (!supported(session_->firmware()))
        return Result::failure(QStringLiteral("cannot trace: the firmware has no trace (Cap:TRACE in its M115)"),
                               Failure::Refused);
    if (const int most = maxHz(session_->firmware()); hz < 1 || hz > most)
        return Result::failure(
            QStringLiteral("cannot trace at %1 Hz: this firmware traces at 1..%2 Hz; nothing sent").arg(hz).arg(most),
            Failure::BadArgument);
    if (running_)
        return Result::failure(QStringLiteral("cannot trace: a trace is running"), Failure::Refused);
    rows_.clear();
    index_.clear();
    sequence_ = {};
    unknown_ = malformed_ = 0;
    firstMalformed_.clear();
    periodMs_ = 0;
    running_ = true;
    const QString command = kTraceWord + QStringLiteral(" S%1").arg(hz);
    const quint64 id = session_->sendTracked(command, [this, done, command](const CommandReply& r) {
        QString error;
        if (!r.accepted) {
            running_ = false;
            error = QStringLiteral("%1 refused: %2").arg(command, r.error);
        } else if ((periodMs_ = periodFrom(r.lines)) <= 0) {
            error = QStringLiteral("%1: the firmware did not say its period (%2...)").arg(command, kPeriodEcho);
        } else {
            for (std::size_t i = 0; i < rows_.size(); ++i)
                rows_[i].tS = double(index_[i]) * periodMs_ / 1000.0;
        }
        if (done)
            done(error);
    });
    if (id == 0) {
        running_ = false;
        return Result::failure(QStringLiteral("cannot send %1: %2").arg(command, session_->protocol()->lastRefusal()));
    }
    return Result::success();
}

Result TraceRecorder::stop(std::function<void(const QString&)> done) {
    if (!session_->protocol() || session_->protocol()->state() != LineProtocol::State::Ready)
        return Result::failure(QStringLiteral("cannot stop the trace: not connected"), Failure::Refused);
    const QString command = kTraceWord + QStringLiteral(" S0");
    const quint64 id = session_->sendTracked(command, [this, done, command](const CommandReply& r) {
        if (r.accepted)
            running_ = false;
        if (done)
            done(r.accepted ? QString() : QStringLiteral("%1 refused: %2").arg(command, r.error));
    });
    if (id == 0) {
        return Result::failure(QStringLiteral("cannot send %1: %2").arg(command, session_->protocol()->lastRefusal()));
    }
    return Result::success();
}

void TraceRecorder::take(const QString& line) {
    if (!running_)
        return; // a trace this session did not start (or one stopped): not ours to record
    std::string why;
    const std::optional<TraceLine> t = parseTraceLine(line.toStdString(), &why);
    if (!t) {
        if (malformed_++ == 0)
            firstMalformed_ = QStringLiteral("'%1': %2").arg(line, QString::fromStdString(why));
        return;
    }
    const std::uint64_t k = sequence_.take(t->seq);
    TraceRow row;
    row.tS = double(k) * periodMs_ / 1000.0;
    row.counts = t->counts;
    row.setpoints = t->setpoints();
    if (session_->homed() == Homed::Yes)
        row.posMm = session_->kinematics().forwardCounts({row.counts[0], row.counts[1], row.counts[2]});
    if (!row.posMm)
        ++unknown_;
    rows_.push_back(row);
    index_.push_back(k);
    emit sampled(row);
}

QString TraceRecorder::summary() const {
    QString s = QStringLiteral("%1 samples").arg(sequence_.received());
    if (periodMs_ > 0)
        s += QStringLiteral(" at %1 ms").arg(periodMs_);
    s += QStringLiteral(", %1 lost").arg(sequence_.lost());
    if (sequence_.lost() > 0)
        s += QStringLiteral(" in %1 gap(s), the largest %2").arg(sequence_.gaps()).arg(sequence_.largestGap());
    if (unknown_ > 0)
        s += QStringLiteral(", %1 without a known position (not homed)").arg(unknown_);
    if (malformed_ > 0)
        s += QStringLiteral(", %1 malformed (first %2)").arg(malformed_).arg(firstMalformed_);
    return s;
}

} // namespace delta::device
