// LineProtocol: handshake, numbering, Resend, windowed streaming, CRC framing, timeouts (docs/protocol.md).
#include "device/line_protocol.h"

#include "core/portable/protocol.h"

#include <algorithm>
#include <cstdio>

namespace delta::device {

namespace {
constexpr int kPhaseRetryMs = 400; // a handshake line without its ok this long after the last byte: again
constexpr int kAfterBannerMs = 150;
constexpr int kNoResetBannerMs = 50; // a link without a board reset: a banner, if any, is there already
constexpr std::size_t kMaxRxLine = 1024;
constexpr int kMaxPendingLines = 200000;
constexpr int kMaxPlannerProbes = 3; // repeats of the last line while the planner is full, until an ok

QString q(std::string_view s) {
    return QString::fromLatin1(s.data(), qsizetype(s.size()));
}

// "ok N<n> P<p> B<b>" exactly (the firmware's ADVANCED_OK form), nothing before or after.
bool isPlainAdvancedOk(std::string_view t) {
    std::size_t i = 0;
    auto word = [&](char letter) {
        if (i >= t.size() || t[i] != letter)
            return false;
        const std::size_t from = ++i;
        while (i < t.size() && t[i] >= '0' && t[i] <= '9')
            ++i;
        return i > from;
    };
    auto space = [&] { return i < t.size() && t[i++] == ' '; };
    return t.substr(0, 3) == "ok " && ((i = 3), word('N')) && space() && word('P') && space() && word('B') &&
           i == t.size();
}
} // namespace

LineProtocol::LineProtocol(Transport* transport, QObject* parent) : LineProtocol(transport, Options{}, parent) {}

LineProtocol::LineProtocol(Transport* transport, Options options, QObject* parent)
    : QObject(parent), transport_(transport), opt_(options) {
    qRegisterMetaType<delta::device::CommandReply>();
    replyTimer_.setSingleShot(true);
    phaseTimer_.setSingleShot(true);
    connect(&replyTimer_, &QTimer::timeout, this, &LineProtocol::onReplyTimeout);
    connect(&phaseTimer_, &QTimer::timeout, this, &LineProtocol::onPhaseTimeout);
    connect(transport_, &Transport::dataReceived, this, &LineProtocol::onData);
    connect(transport_, &Transport::linkLost, this, [this] { suspend(); });
}

LineProtocol::~LineProtocol() = default;

// ---- handshake -------------------------------------------------------------------------------

void LineProtocol::begin() {
    dropAll(QStringLiteral("firmware restarted"));
    acked_ = 0;
    completed_ = 0;
    nextNumber_ = 1;
    resendFrom_ = 1;
    crcActive_ = false;
    crcLines_ = false;
    fwStrong_ = false;
    plainOksInRow_ = 0;
    hsNumber_ = 0;
    hsCheckedLines_.clear();
    hsCapTries_ = hsStableTries_ = hsPhaseRetries_ = 0;
    hsResumePhase_ = Phase::None;
    window_ = opt_.maxWindow;
    haveN_ = false;
    capacity_ = 1;
    plannerFree_ = -1;
    plannerSlots_ = 0;
    planned_.clear();
    info_ = FirmwareInfo{};
    pendingError_.clear();
    pendingLines_.clear();
    resendOkPending_ = false;
    framingLast_ = -1;
    staleResends_ = 0;
    extraOks_ = 0;
    timeoutsInRow_ = 0;
    plannerProbes_ = 0;
    rx_.clear();
    garbageBytes_ = 0;
    sawText_ = false;
    replyTimer_.stop();
    state_ = State::Handshaking;
    phase_ = Phase::Banner;
    handshakeClock_.start();
    phaseTimer_.start(transport_->resetsOnOpen() ? opt_.bannerWaitMs : kNoResetBannerMs);
}

void LineProtocol::probe() {
    // Every handshake line is numbered, so that its ok can be told from a stale one (the ok's N is
    // the line it answers): N0 M110 N0 resets the numbering whatever it was. The empty line ends
    // any partial line left in the firmware's receive buffer.
    phase_ = Phase::ResetLine;
    pendingError_.clear();
    sendPhaseLine(0, "M110 N0", true);
}

void LineProtocol::sendPhaseLine(long number, const std::string& command, bool leadingNewline) {
    hsNumber_ = number;
    hsCommand_ = command;
    hsDroppedAtSend_ = stats_.droppedReplies;
    hsSawName_ = false;
    hsCaps_ = FirmwareInfo{};
    hsCaps_.banner = info_.banner;
    hsGrew_ = false;
    // CRC framing once the firmware is known to be ours (a DeltaStudio firmware takes a CRC-framed
    // numbered line in either framing) or is seen to demand it; Marlin's XOR framing before that.
    const bool crc = fwStrong_ || info_.isDeltaStudio();
    const std::string framed = crc ? frameCrc(number, command) : framePlain(number, command);
    writeRaw(leadingNewline ? "\n" + framed : framed);
    phaseTimer_.start(kPhaseRetryMs);
}

void LineProtocol::onPhaseTimeout() {
    if (state_ != State::Handshaking)
        return;
    if (phase_ == Phase::Banner) {
        probe();
        return;
    }
    if (phase_ == Phase::Resume) {
        // No reset banner: the firmware kept running. Resend whatever it has not confirmed.
        state_ = State::Ready;
        phase_ = Phase::None;
        heard_.start();
        writeRaw("\n", false);
        rewind(QStringLiteral("link reopened"));
        emit ready();
        pump();
        return;
    }
    if (handshakeClock_.elapsed() >= opt_.handshakeTimeoutMs) {
        const double s = opt_.handshakeTimeoutMs / 1000.0;
        if (info_.isDeltaStudio() && opt_.useCrc &&
            (phase_ == Phase::Crc || phase_ == Phase::CrcCheck || (phase_ == Phase::Capabilities && !info_.crc16)))
            fail(QStringLiteral("CRC framing could not be negotiated with %1 within %2 s (%3 of the firmware's lines "
                                "were unreadable): the link is too noisy; not falling back to plain framing")
                     .arg(info_.firmwareName)
                     .arg(s)
                     .arg(stats_.droppedReplies));
        else if (!sawText_ && garbageBytes_ > 0)
            fail(QStringLiteral("received %1 bytes that are not text and no reply within %2 s: wrong baud rate? (%3)")
                     .arg(garbageBytes_)
                     .arg(s)
                     .arg(transport_->description()));
        else if (!sawText_)
            fail(QStringLiteral("no reply from the firmware within %1 s on %2 (wrong port, firmware not running, "
                                "or wrong baud rate?)")
                     .arg(s)
                     .arg(transport_->description()));
        else
            fail(QStringLiteral("the device on %1 answers, but not as a G-code firmware (no ok to M110/M115 "
                                "within %2 s)")
                     .arg(transport_->description())
                     .arg(s));
        return;
    }
    // No answer to this phase's line: again at the next number (a Resend corrects the number if
    // the firmware did not get it); every fourth time from the numbering reset.
    ++stats_.handshakeRetries;
    if (phase_ == Phase::ResetLine || ++hsPhaseRetries_ % 4 == 0) {
        if (phase_ != Phase::ResetLine)
            hsResumePhase_ = phase_;
        probe();
    } else {
        sendPhaseLine(hsNumber_ + 1, hsCommand_, true);
    }
}

void LineProtocol::takeCapability(FirmwareInfo& info, const QString& t) {
    if (t.startsWith(QLatin1String("FIRMWARE_NAME:"))) {
        const int end = t.indexOf(QLatin1String(" SOURCE_CODE_URL:"));
        info.firmwareName = t.mid(14, end < 0 ? -1 : end - 14).trimmed();
        const int pv = t.indexOf(QLatin1String("PROTOCOL_VERSION:"));
        if (pv >= 0)
            info.protocolVersion = t.mid(pv + 17).section(QLatin1Char(' '), 0, 0);
        hsSawName_ = true;
    } else if (t.startsWith(QLatin1String("Cap:"))) {
        const QString cap = t.mid(4);
        info.capabilities << cap;
        const bool on = cap.endsWith(QLatin1String(":1"));
        const QString name = cap.section(QLatin1Char(':'), 0, 0);
        namespace pr = portable::protocol;
        const QByteArray key = name.toLatin1();
        switch (pr::capByName(key.constData(), unsigned(key.size()))) {
        case pr::Cap::AdvancedOk:
            info.advancedOk = on;
            break;
        case pr::Cap::EmergencyParser:
            info.emergencyParser = on;
            break;
        case pr::Cap::AutoreportPos:
            info.autoreportPos = on;
            break;
        case pr::Cap::JogCancelByte:
            info.jogCancelByte = on;
            break;
        case pr::Cap::Crc16:
            info.crc16 = on;
            break;
        case pr::Cap::StepCapture:
            info.stepCapture = on;
            break;
        case pr::Cap::Autotune:
            info.autotune = on;
            break;
        case pr::Cap::HaltOnRefusal:
            info.haltOnRefusal = on;
            break;
        case pr::Cap::AutotuneSamples:
            info.autotuneSamples = on;
            break;
        case pr::Cap::JobLineCount:
            info.jobLineCount = on;
            break;
        case pr::Cap::FeedHold:
            info.feedHold = on;
            break;
        case pr::Cap::ExecReport:
            info.execReport = on;
            break;
        case pr::Cap::BareStops:
            info.bareStops = on;
            break;
        case pr::Cap::Trace:
            info.trace = on;
            break;
        case pr::Cap::Count:
            if (name == QLatin1String(pr::kRxBufferCap))
                info.rxBufferBytes = std::max(0, cap.section(QLatin1Char(':'), 1, 1).toInt());
            else if (name == QLatin1String(pr::kTraceMaxHzCap))
                info.traceMaxHz = std::clamp(cap.section(QLatin1Char(':'), 1, 1).toInt(), 0, pr::kTraceMaxHz);
            break;
        }
    }
}

void LineProtocol::handshakeReply(const Reply& r, bool crcFramed) {
    switch (r.kind) {
    case Reply::Kind::Start:
        // A reset (a board resets when its port opens): start over once the banner is through.
        crcActive_ = false;
        fwStrong_ = false;
        phase_ = Phase::Banner;
        phaseTimer_.start(kAfterBannerMs);
        return;
    case Reply::Kind::Text:
        handshakeText(r, crcFramed);
        return;
    case Reply::Kind::Error:
        pendingError_ = q(r.text);
        if (pendingError_.contains(QLatin1String("CRC framing required")))
            fwStrong_ = true;
        return;
    case Reply::Kind::Resend:
        // The firmware did not take a line (ours, or one left from before): whatever phase this
        // is, its line again at the number the firmware wants (M110 is taken at any number).
        if (phase_ == Phase::Banner)
            return;
        if (phase_ == Phase::ResetLine)
            sendPhaseLine(0, hsCommand_, true);
        else if (r.number >= 0)
            sendPhaseLine(r.number, hsCommand_, true);
        return;
    case Reply::Kind::Ok:
        handshakeOk(r, crcFramed);
        return;
    case Reply::Kind::Alarm:
    case Reply::Kind::Action:
        emitAlarmOrAction(r);
        return;
    case Reply::Kind::Busy:
        return;
    }
}

void LineProtocol::emitAlarmOrAction(const Reply& r) {
    if (r.kind == Reply::Kind::Alarm)
        emit alarm(q(r.code), q(r.text));
    else
        emit action(q(r.code), q(r.text));
}

void LineProtocol::handshakeText(const Reply& r, bool crcFramed) {
    if (r.text.rfind("echo:DeltaStudio firmware", 0) == 0) {
        info_.banner = q(r.text);
        if (phase_ == Phase::Banner)
            phaseTimer_.start(kAfterBannerMs);
    } else if (phase_ == Phase::Capabilities || phase_ == Phase::CrcCheck) {
        takeCapability(hsCaps_, q(r.text));
        const QString t = q(r.text);
        if (crcFramed && (t.startsWith(QLatin1String("FIRMWARE_NAME:")) || t.startsWith(QLatin1String("Cap:"))) &&
            !hsCheckedLines_.contains(t)) {
            hsCheckedLines_ << t; // CRC-checked: true, whichever try it came in
            hsGrew_ = true;
        }
    }
    emit received(q(r.text));
}

void LineProtocol::handshakeOk(const Reply& r, bool crcFramed) {
    const QString error = pendingError_;
    pendingError_.clear();
    if (phase_ == Phase::Banner || phase_ == Phase::None)
        return;
    // Only the ok of this phase's own line counts: no error before it (that ok is a refused
    // line's), and its N is this line's number (a Marlin without N: taken as it comes).
    if (!error.isEmpty())
        return;
    if (r.number >= 0 && r.number != hsNumber_)
        return; // a stale ok, or a corrupted one
    if (r.bufferFree >= 0)
        capacity_ = std::max(capacity_, r.bufferFree);
    if (r.number >= 0 && r.bufferFree >= 0)
        haveN_ = true;
    const bool clean = stats_.droppedReplies == hsDroppedAtSend_;
    if (phase_ == Phase::ResetLine) {
        // On, from the phase a retry started over from (the CRC framing found since stays).
        const bool crcPhase = hsResumePhase_ == Phase::Crc || hsResumePhase_ == Phase::CrcCheck;
        const Phase next = crcPhase ? hsResumePhase_ : Phase::Capabilities;
        hsResumePhase_ = Phase::None;
        phase_ = next;
        sendPhaseLine(hsNumber_ + 1, next == Phase::Crc ? DELTA_PROTOCOL_M_STRONG_FRAMING " S1" : "M115", false);
    } else if (phase_ == Phase::Capabilities) {
        capabilitiesOk(crcFramed, clean);
    } else if (phase_ == Phase::Crc) {
        // The firmware switched after this ok. Check it with M115 in CRC framing: its replies
        // must come CRC-framed, and they give the capabilities, every line checked.
        crcActive_ = true;
        phase_ = Phase::CrcCheck;
        sendPhaseLine(hsNumber_ + 1, "M115", false);
    } else if (phase_ == Phase::CrcCheck) {
        if (!crcFramed) {
            // Plain replies: the M1100 S1 the firmware ran was not ours (a corrupted line that
            // passed the XOR check) or it never switched. Ask again.
            ++stats_.handshakeRetries;
            crcActive_ = false;
            phase_ = Phase::Crc;
            sendPhaseLine(hsNumber_ + 1, DELTA_PROTOCOL_M_STRONG_FRAMING " S1", false);
        } else {
            checkedCapabilities(clean);
        }
    }
}

// The ok of M115 in plain framing: its capabilities decide the framing.
void LineProtocol::capabilitiesOk(bool crcFramed, bool clean) {
    if (!hsSawName_) { // its FIRMWARE_NAME line was lost: ask again
        if (handshakeClock_.elapsed() >= opt_.handshakeTimeoutMs) {
            // It answers every M115 promptly, never with a name: not a lost line.
            fail(QStringLiteral("the device on %1 answers G-code but does not identify itself (no "
                                "FIRMWARE_NAME in its M115 reply within %2 s); not driving it")
                     .arg(transport_->description())
                     .arg(opt_.handshakeTimeoutMs / 1000.0));
            return;
        }
        ++stats_.handshakeRetries;
        sendPhaseLine(hsNumber_ + 1, "M115", false);
        return;
    }
    const bool ours = hsCaps_.isDeltaStudio();
    if (crcFramed) {
        // Already in CRC framing (an earlier session left it so): as the check below.
        crcActive_ = true;
        checkedCapabilities(clean);
    } else if (ours && opt_.useCrc && !hsCaps_.crc16) {
        // A line was lost, or our own firmware without its DELTA_CRC16 line: that line was
        // garbled (it always has it). Ask again rather than fall back to plain framing.
        ++stats_.handshakeRetries;
        mergeName();
        sendPhaseLine(hsNumber_ + 1, "M115", false);
    } else if (hsCaps_.crc16 && opt_.useCrc) {
        mergeName();
        phase_ = Phase::Crc;
        sendPhaseLine(hsNumber_ + 1, DELTA_PROTOCOL_M_STRONG_FRAMING " S1", false);
    } else {
        // No CRC framing on offer (a Marlin) or not wanted: plain, and said so.
        info_ = hsCaps_;
        emit framingNote(opt_.useCrc ? QStringLiteral("plain framing: the firmware offers no CRC framing "
                                                      "(no Cap:DELTA_CRC16)")
                                     : QStringLiteral("plain framing (CRC framing not wanted)"));
        finishHandshake();
    }
}

void LineProtocol::checkedCapabilities(bool clean) {
    // The capabilities from CRC-checked lines only. A try in which no line was unreadable has them
    // all. Otherwise the lines of every try are pooled (each one checked): done once the pool has
    // the FIRMWARE_NAME line and stayed the same over kStableCapTries tries in a row, after at least
    // kMinCapTries (a line of ~25 bytes is garbled in ~22 % of the tries at 1 % per byte; lost in
    // all of 8 tries: ~6e-6).
    ++hsCapTries_;
    hsStableTries_ = hsGrew_ ? 0 : hsStableTries_ + 1;
    const bool named = std::any_of(hsCheckedLines_.cbegin(), hsCheckedLines_.cend(),
                                   [](const QString& l) { return l.startsWith(QLatin1String("FIRMWARE_NAME:")); });
    if (!(clean && hsSawName_) && !(named && hsCapTries_ >= kMinCapTries && hsStableTries_ >= kStableCapTries)) {
        ++stats_.handshakeRetries;
        sendPhaseLine(hsNumber_ + 1, "M115", false);
        return;
    }
    FirmwareInfo info;
    info.banner = info_.banner;
    if (clean && hsSawName_) {
        info = hsCaps_;
    } else {
        // In the firmware's order: the name first, the capabilities as they came.
        for (const QString& l : hsCheckedLines_)
            if (l.startsWith(QLatin1String("FIRMWARE_NAME:")))
                takeCapability(info, l);
        for (const QString& l : hsCheckedLines_)
            if (l.startsWith(QLatin1String("Cap:")))
                takeCapability(info, l);
    }
    info_ = info;
    crcLines_ = true;
    finishHandshake();
}

void LineProtocol::mergeName() {
    // Keep what plain framing told (name, CRC on offer) for the next phase's framing choice.
    info_.firmwareName = hsCaps_.firmwareName;
    info_.protocolVersion = hsCaps_.protocolVersion;
    info_.crc16 = hsCaps_.crc16;
}

void LineProtocol::finishHandshake() {
    phaseTimer_.stop();
    // The firmware's last line is the last phase's.
    acked_ = completed_ = hsNumber_;
    nextNumber_ = resendFrom_ = hsNumber_ + 1;
    phase_ = Phase::None;
    state_ = State::Ready;
    timeoutsInRow_ = 0;
    heard_.start();
    emit ready();
    pump();
}

void LineProtocol::fail(const QString& reason) {
    phaseTimer_.stop();
    replyTimer_.stop();
    state_ = State::Failed;
    phase_ = Phase::None;
    dropAll(reason);
    emit failed(reason);
}

void LineProtocol::resume() {
    rx_.clear();
    pendingError_.clear();
    pendingLines_.clear();
    resendOkPending_ = false;
    framingLast_ = -1;
    staleResends_ = 0;
    timeoutsInRow_ = 0;
    plannerProbes_ = 0;
    state_ = State::Handshaking;
    phase_ = Phase::Resume;
    handshakeClock_.start();
    phaseTimer_.start(opt_.resumeWaitMs);
}

void LineProtocol::suspend() {
    phaseTimer_.stop();
    replyTimer_.stop();
    if (state_ != State::Failed)
        state_ = State::Closed;
    phase_ = Phase::None;
    rx_.clear();
}

// ---- sending ---------------------------------------------------------------------------------

quint64 LineProtocol::send(const QString& command, double runS) {
    const QByteArray bytes = command.toLatin1();
    if (bytes.isEmpty() || std::size_t(bytes.size()) > kMaxCommandBytes) {
        lastRefusal_ = bytes.isEmpty() ? QStringLiteral("empty command")
                                       : QStringLiteral("command longer than %1 bytes").arg(kMaxCommandBytes);
        return 0;
    }
    if (bytes.contains('\n') || bytes.contains('\r') || bytes.contains('*') || bytes.contains('^') ||
        bytes.contains(';')) {
        lastRefusal_ = QStringLiteral("command contains a line break, comment or framing character");
        return 0;
    }
    Entry e;
    e.id = nextId_++;
    e.command = bytes.toStdString();
    e.runS = runS > 0 ? runS : 0;
    const quint64 id = e.id;
    queue_.push_back(std::move(e));
    if (!dispatching_)
        pump();
    return id;
}

const LineProtocol::Entry* LineProtocol::entry(long number) const {
    const long index = number - (completed_ + 1);
    if (index < 0 || index >= long(sent_.size()))
        return nullptr;
    return &sent_[std::size_t(index)];
}

double LineProtocol::pendingRunS() const {
    double s = 0;
    for (const Entry& e : sent_)
        s += e.runS;
    for (double r : planned_)
        s += r;
    return s;
}

qint64 LineProtocol::pendingBoundMs() const {
    return qint64(opt_.replyTimeoutMs) * opt_.maxTimeouts + qint64(1000.0 * kPendingRunMargin * pendingRunS());
}

std::size_t LineProtocol::unconfirmedBytes() const {
    std::size_t bytes = 0;
    for (auto it = sent_.rbegin(); it != sent_.rend() && it->number > acked_; ++it)
        bytes += it->wireBytes;
    return bytes;
}

int LineProtocol::lineWindow() const {
    if (!(info_.advancedOk || Dialect::fromFirmware(info_).advancedOkWithoutCap()) || !haveN_)
        return 1;
    // With a known receive buffer the firmware itself stops reading it while its command buffer is
    // full, so lines may wait there: the byte budget is the limit. Without one (a Marlin), only as
    // many lines as its command buffer holds.
    const int lines = lineWindowCeiling();
    // Fewer on a noisy link: the firmware takes only the next number, so a line it refuses costs
    // every line written after it again (go-back-N); the window halves at each loss and grows back
    // by one line per window's worth of lines that got through (additive increase).
    const int adaptive = std::max(kMinWindow, int(window_));
    return std::clamp(std::min(lines, adaptive), 1, std::max(1, opt_.maxWindow));
}

std::size_t LineProtocol::byteBudget() const {
    if (opt_.maxUnconfirmedBytes > 0)
        return std::size_t(opt_.maxUnconfirmedBytes);
    if (info_.rxBufferBytes <= 0)
        return kDefaultUnconfirmedBytes;
    // Half of it, less what emergency and blank lines may add: a Resend or a timeout writes every
    // unconfirmed line again while the old copies may still be waiting in the buffer.
    return std::size_t(std::max(kMaxWireLineBytes + 1, std::size_t(info_.rxBufferBytes - kRxMarginBytes) / 2));
}

void LineProtocol::pump() {
    if (state_ != State::Ready)
        return;
    if (extraOks_ > 0 && !haveN_)
        return; // without N, an emergency line's ok must come in before the next line goes out
    while (resendFrom_ < nextNumber_) {
        if (const Entry* e = entry(resendFrom_)) {
            ++stats_.linesResent;
            writeEntry(*e);
        }
        ++resendFrom_;
    }
    const long limit = lineWindow();
    const std::size_t budget = byteBudget();
    std::size_t inFlight = unconfirmedBytes();
    while (!queue_.empty()) {
        const long outstanding = (nextNumber_ - 1) - completed_;
        if (outstanding >= limit)
            break;
        const std::string framed = frame(nextNumber_, queue_.front().command);
        // Fewer lines than the command buffer holds always fit; more only within the byte budget.
        const bool fitsCommandBuffer = info_.rxBufferBytes > 0 && outstanding < capacity_;
        if (outstanding > 0 && !fitsCommandBuffer && inFlight + framed.size() > budget)
            break;
        Entry e = std::move(queue_.front());
        queue_.pop_front();
        e.number = nextNumber_++;
        e.wireBytes = framed.size();
        inFlight += framed.size();
        resendFrom_ = nextNumber_;
        sent_.push_back(std::move(e));
        ++stats_.linesSent;
        writeRaw(framed);
    }
    armReplyTimer();
}

std::string LineProtocol::frame(long number, const std::string& command) const {
    return crcActive_ || crcLines_ ? frameCrc(number, command) : framePlain(number, command);
}

void LineProtocol::writeEntry(const Entry& e) {
    writeRaw(frame(e.number, e.command));
}

void LineProtocol::writeRaw(const std::string& bytes, bool console) {
    stats_.bytesWritten += bytes.size();
    transport_->write(QByteArray(bytes.data(), qsizetype(bytes.size())));
    if (console) {
        std::string_view v(bytes);
        while (!v.empty() && v.front() == '\n')
            v.remove_prefix(1);
        while (!v.empty() && v.back() == '\n')
            v.remove_suffix(1);
        if (!v.empty())
            emit consoleLine(true, q(v));
    }
}

bool LineProtocol::answersAtOnce(const std::string& command) const {
    // Lines whose ok comes as soon as the firmware has read them: not a wait (G4, M400, M18/M84
    // after the moves), not a long command or report (G28, M115, M303, M500..M503, M665, M1101,
    // M1104), not a move into a planner that may be full.
    static const char* const kSlow[] = {"G4",   "G28",  "M18",  "M84",   "M115",  "M303",  "M400", "M500",
                                        "M501", "M503", "M665", "M1101", "M1104", "M1106", "M1105"};
    const std::size_t end = std::min(command.find(' '), command.size());
    const std::string word = command.substr(0, end);
    for (const char* s : kSlow)
        if (word == s)
            return false;
    if (word == "G0" || word == "G1")
        return plannerFree_ > 1;
    return true;
}

int LineProtocol::replyWaitMs() const {
    // A reply lost on the wire is noticed sooner when every line in flight answers at once; a
    // repeat is harmless in CRC framing (the firmware answers its last line again without running
    // it, and takes nothing twice).
    if (opt_.quickReplyTimeoutMs <= 0 || !crcActive_ || plannerFree_ < 0)
        return opt_.replyTimeoutMs;
    for (const Entry& e : sent_)
        if (!answersAtOnce(e.command))
            return opt_.replyTimeoutMs;
    return std::min(opt_.quickReplyTimeoutMs, opt_.replyTimeoutMs);
}

void LineProtocol::armReplyTimer() {
    if (sent_.empty())
        replyTimer_.stop();
    else if (!replyTimer_.isActive())
        replyTimer_.start(replyWaitMs());
}

void LineProtocol::emergency(Emergency e, bool dropQueuedLines) {
    if (dropQueuedLines)
        dropQueued();
    // A single out-of-band byte: no line, no reply, the same in every framing.
    const auto writeByte = [this](uint8_t byte, const char* what) {
        stats_.bytesWritten += 1;
        transport_->write(QByteArray(1, char(byte)));
        emit consoleLine(true, QStringLiteral("<%1 0x%2>").arg(QLatin1String(what)).arg(byte, 2, 16, QLatin1Char('0')));
    };
    switch (e) {
    case Emergency::Stop:
        writeRaw("M112\n");
        break;
    case Emergency::QuickStop:
    case Emergency::JogCancel:
        // The jog-cancel byte is the firmware's quick stop (M410's action): a bare M410 would be
        // refused by CRC framing with an Error and a Resend.
        if (info_.jogCancelByte) {
            writeByte(portable::protocol::kJogCancelByte, e == Emergency::JogCancel ? "jog cancel" : "quick stop");
            return;
        }
        writeRaw("M410\n");
        break;
    case Emergency::Break:
        writeRaw("M108\n");
        break;
    case Emergency::FeedHold:
    case Emergency::Resume:
        if (info_.feedHold)
            writeByte(e == Emergency::FeedHold ? portable::protocol::kFeedHoldByte : portable::protocol::kResumeByte,
                      e == Emergency::FeedHold ? "feed hold" : "resume");
        return;
    }
    // The bare line still reaches the parser. CRC framing refuses it there with a Resend (not
    // ours to act on) unless the firmware takes bare stops (Cap:BARE_STOPS: its ok names the last
    // line taken, as any numbered ok); plain framing without N gives an ok that must not finish a
    // queued line.
    if (crcActive_) {
        if (!info_.bareStops)
            ++staleResends_;
    } else if (!haveN_ && e != Emergency::Stop) {
        ++extraOks_;
        QTimer::singleShot(1000, this, [this] {
            if (extraOks_ > 0) {
                extraOks_ = 0;
                pump();
            }
        });
    }
}

int LineProtocol::dropQueued() {
    const int n = int(queue_.size());
    std::deque<Entry> dropped;
    dropped.swap(queue_);
    for (const Entry& e : dropped)
        finish(e, false, QStringLiteral("cancelled"), false);
    return n;
}

void LineProtocol::dropAll(const QString& why) {
    std::deque<Entry> h, qu;
    h.swap(sent_);
    qu.swap(queue_);
    if (!h.empty())
        completed_ = acked_ = h.back().number;
    resendFrom_ = nextNumber_;
    pendingLines_.clear();
    planned_.clear();
    for (const Entry& e : h)
        finish(e, false, why, false);
    for (const Entry& e : qu)
        finish(e, false, why, false);
}

void LineProtocol::rewind(const QString& why) {
    if (sent_.empty())
        return;
    // Everything the firmware has not confirmed; when it has all of it, the last line again, to
    // make it answer (CRC framing answers a repeat of its last line with ok, not executing it).
    resendFrom_ = acked_ < nextNumber_ - 1 ? acked_ + 1 : nextNumber_ - 1;
    emit resending(resendFrom_, why);
}

// ---- receiving -------------------------------------------------------------------------------

void LineProtocol::onData(const QByteArray& bytes) {
    stats_.bytesReceived += std::uint64_t(bytes.size());
    dispatching_ = true;
    for (char c : bytes) {
        if (c == '\n') {
            std::string line;
            line.swap(rx_);
            if (!line.empty() && line.back() == '\r')
                line.pop_back();
            if (!line.empty())
                onLine(line);
        } else if (rx_.size() < kMaxRxLine) {
            rx_ += c;
        } else {
            garbageBytes_ += rx_.size();
            ++stats_.droppedReplies;
            rx_.clear();
        }
    }
    dispatching_ = false;
    pump();
}

void LineProtocol::onLine(std::string_view raw) {
    std::string_view text;
    const CrcCheck check = checkReplyCrc(raw, text);
    std::string escaped;
    if (!isPrintableText(text)) {
        // A line with a byte that is not text: the firmware's own (a refusal echoing a byte it
        // was sent, its CRC good), or an error line in plain framing, is kept, the bytes shown
        // escaped: dropping it would let the ok after it count as success. Anything else is noise.
        const bool errorLine = text.rfind("Error:", 0) == 0;
        if (check != CrcCheck::Valid && !(errorLine && !crcActive_ && check == CrcCheck::None)) {
            garbageBytes_ += raw.size();
            ++stats_.droppedReplies;
            emit consoleLine(
                false, QStringLiteral("<%1 unreadable bytes dropped: %2>").arg(raw.size()).arg(q(escapeText(raw))));
            return;
        }
        escaped = escapeText(text);
        text = escaped;
    }
    const bool handshaking = state_ == State::Handshaking && phase_ != Phase::Resume;
    const bool banner = raw == "start" || raw.rfind("echo:DeltaStudio firmware", 0) == 0; // always plain
    const bool accept = check == CrcCheck::Valid
                            ? takeCrcLine(handshaking)
                            : banner || (check == CrcCheck::None && takePlainLine(text, handshaking));
    if (!accept) {
        ++stats_.droppedReplies;
        emit consoleLine(false, QStringLiteral("<line with a bad CRC dropped: %1>").arg(q(escapeText(raw))));
        return;
    }
    sawText_ = true;
    emit consoleLine(false, q(text));
    // A readable line from the firmware shows it working (a long report, a capture): the reply
    // timeout starts again, but not for the position auto-report (M154), which comes whatever
    // happens to the lines; an unreadable line shows nothing.
    const bool autoReport = text.rfind("X:", 0) == 0 && text.find(" Count ") != std::string_view::npos;
    if (!autoReport)
        heard_.start();
    if (!sent_.empty() && !autoReport)
        replyTimer_.start(replyWaitMs());
    const Reply r = parseReply(text);
    if (handshaking) {
        handshakeReply(r, check == CrcCheck::Valid);
        return;
    }
    if (r.kind == Reply::Kind::Start) {
        // A reset: the firmware lost its queue, its numbering and the CRC framing.
        phaseTimer_.stop();
        replyTimer_.stop();
        crcActive_ = false;
        state_ = State::Closed;
        phase_ = Phase::None;
        dropAll(QStringLiteral("firmware restarted"));
        emit firmwareRestarted();
        return;
    }
    onReply(r);
}

// A line with a valid CRC: always taken; it shows the firmware in CRC framing.
bool LineProtocol::takeCrcLine(bool handshaking) {
    plainOksInRow_ = 0;
    if (handshaking)
        fwStrong_ = true;
    else if (!crcActive_ && crcLines_) {
        crcActive_ = true; // the firmware is in CRC framing again (a renegotiation's ok was lost)
        emit framingNote(QStringLiteral("CRC framing back: the firmware answers CRC-framed"));
    }
    return true;
}

// A line without a CRC (the banner aside): taken in plain framing, and while handshaking unless the
// firmware is known to be in CRC framing; in CRC framing a run of plain oks renegotiates it.
bool LineProtocol::takePlainLine(std::string_view text, bool handshaking) {
    // A plain ok in full ADVANCED_OK form cannot be a CRC-framed line with a corrupted mark: its
    // end would have to be the CRC's 5 bytes gone. It shows the firmware answering in plain framing.
    const bool plainOk = isPlainAdvancedOk(text);
    if (handshaking) {
        if (plainOk)
            fwStrong_ = false;
        return plainOk || !fwStrong_;
    }
    if (!crcActive_)
        return true;
    if (!plainOk || ++plainOksInRow_ < 2)
        return false;
    // Every reply comes plain while this side expects CRC framing (an M1100 that one side
    // took and the other did not): read plain replies, the lines stay CRC-framed (taken in
    // either framing), and switch the firmware to CRC framing again.
    plainOksInRow_ = 0;
    crcActive_ = false;
    ++stats_.framingResyncs;
    emit framingNote(QStringLiteral("framing mismatch: the firmware answers in plain framing; switching it "
                                    "to CRC framing again"));
    Entry e;
    e.command = DELTA_PROTOCOL_M_STRONG_FRAMING " S1";
    queue_.push_front(std::move(e));
    return true;
}

// An ok: the command it answers is done (with the error that came before it, if any).
void LineProtocol::onOk(const Reply& r) {
    timeoutsInRow_ = 0;
    plannerProbes_ = 0;
    if (r.bufferFree >= 0)
        capacity_ = std::max(capacity_, r.bufferFree);
    plannerFree_ = r.plannerFree;
    plannerSlots_ = std::max(plannerSlots_, r.plannerFree);
    const QString error = pendingError_;
    pendingError_.clear();
    if (framingLast_ >= 0) {
        // A framing refusal whose Resend line was lost: act on its "Last Line" instead.
        const long want = framingLast_ + 1;
        framingLast_ = -1;
        handleResend(want);
        resendOkPending_ = true;
    }
    if (resendOkPending_) { // the ok of a line the framing refused
        resendOkPending_ = false;
        if (r.number >= 0 && r.number < nextNumber_)
            confirmThrough(r.number);
        return;
    }
    if (r.number >= 0 && r.bufferFree >= 0) {
        haveN_ = true;
        if (r.number >= nextNumber_)
            return; // more than was ever sent: a corrupted reply (plain framing)
        // Lines still in the command buffer after this ok: capacity − B. Ours names the last line it
        // took, the ok is for the one before them; a Marlin names the ok's own line, they follow it.
        const long held = capacity_ - r.bufferFree;
        const bool ownLine = Dialect::fromFirmware(info_).okNamesItsOwnLine();
        confirmThrough(ownLine ? r.number + held : r.number);
        const long line = ownLine ? r.number : r.number - held;
        if (line > completed_)
            completeThrough(line, error);
        return;
    }
    if (extraOks_ > 0 && sent_.empty()) {
        --extraOks_;
    } else if (!sent_.empty()) {
        completeThrough(sent_.front().number, error);
    }
}

// An Error: line: a framing refusal (its Last Line kept for a lost Resend), a halt, or the pending command's error.
void LineProtocol::onError(const Reply& r) {
    if (r.text.find("CRC framing required") != std::string::npos && info_.crc16)
        crcLines_ = true; // the firmware is in CRC framing: every line from here on in it
    // Framing refusals end in ", Last Line: <n>" (docs/protocol.md); they are never a
    // command's error, and their Resend may be lost on a noisy line.
    const QString text = q(r.text);
    if (Dialect::halts(text)) {
        emit alarm(QLatin1String(Dialect::kHaltedAlarm), text);
        return;
    }
    const int at = text.lastIndexOf(QLatin1String(", Last Line: "));
    bool isNumber = false;
    const long last = at >= 0 ? text.mid(at + 13).trimmed().toLong(&isNumber) : -1;
    if (isNumber)
        framingLast_ = last;
    else
        pendingError_ = text;
}

void LineProtocol::onReply(const Reply& r) {
    switch (r.kind) {
    case Reply::Kind::Ok:
        onOk(r);
        return;
    case Reply::Kind::Resend:
        pendingError_.clear(); // the error was about framing, not about the command
        framingLast_ = -1;
        resendOkPending_ = true;
        handleResend(r.number);
        return;
    case Reply::Kind::Busy:
        emit busy(q(r.text));
        return;
    case Reply::Kind::Error:
        onError(r);
        return;
    case Reply::Kind::Alarm:
    case Reply::Kind::Action:
        emitAlarmOrAction(r);
        return;
    case Reply::Kind::Start:
        return;
    case Reply::Kind::Text:
        // A firmware that does not know the command says so and then sends its ok: the command failed.
        if (const QString refusal = Dialect::unknownCommandRefusal(q(r.text)); !refusal.isEmpty())
            pendingError_ = refusal;
        // A trace sample (M1109) answers no command: it goes out as received, never into the reply
        // of the command pending (a trace left on while idle would fill that list up to its cap).
        if (pendingLines_.size() < kMaxPendingLines && !r.text.starts_with(portable::protocol::kTracePrefix))
            pendingLines_ << q(r.text);
        emit received(q(r.text));
        return;
    }
}

void LineProtocol::handleResend(long want) {
    ++stats_.resendRequests;
    if (want - 1 < nextNumber_)
        confirmThrough(want - 1);
    if (staleResends_ > 0) {
        --staleResends_; // an echo of a copy written before the last rewind
        return;
    }
    if (want < nextNumber_ && want < resendFrom_) {
        shrinkWindow();
        staleResends_ = (nextNumber_ - 1) - want;
        resendFrom_ = want;
        emit resending(want, QStringLiteral("firmware asked to resend"));
    }
}

void LineProtocol::shrinkWindow() {
    window_ = std::max(double(kMinWindow), std::min(window_, double(lineWindowCeiling())) / 2);
}

int LineProtocol::lineWindowCeiling() const {
    // What the window is at most (the firmware's buffers, maxWindow), to halve from.
    // A stock Marlin's B counts the line its ok is for: its command buffer holds B + 1 (BUFSIZE).
    const int marlinSlots = Dialect::fromFirmware(info_).okNamesItsOwnLine() ? capacity_ + 1 : capacity_;
    const int lines = info_.rxBufferBytes > 0 ? opt_.maxWindow : marlinSlots;
    return std::max(1, std::min(lines, opt_.maxWindow));
}

void LineProtocol::confirmThrough(long number) {
    number = std::min(number, nextNumber_ - 1);
    if (number <= acked_)
        return;
    acked_ = number;
    staleResends_ = 0; // a line written after the last rewind got through: every older copy is done
    if (resendFrom_ <= acked_)
        resendFrom_ = std::min(acked_ + 1, nextNumber_);
    emit confirmed(acked_);
}

void LineProtocol::completeThrough(long number, const QString& refusal) {
    confirmThrough(number);
    while (!sent_.empty() && sent_.front().number <= number) {
        Entry e = std::move(sent_.front());
        sent_.pop_front();
        completed_ = e.number;
        const bool last = e.number == number;
        const bool accepted = !(last && !refusal.isEmpty());
        if (accepted)
            framingChangedBy(e.command);
        window_ = std::min(double(std::max(1, opt_.maxWindow)), window_ + 1.0 / std::max(1.0, window_));
        if (accepted && e.runS > 0)
            planned_.push_back(e.runS);
        finish(e, accepted, last ? refusal : QString(), last);
    }
    // What the planner may still hold: the moves its last ok said are planned (without P: the
    // last maxWindow lines with a run time).
    const std::size_t held = plannerFree_ >= 0 ? std::size_t(std::max(0, plannerSlots_ - plannerFree_))
                                               : std::size_t(std::max(1, opt_.maxWindow));
    while (planned_.size() > held)
        planned_.pop_front();
    replyTimer_.stop();
    armReplyTimer();
    if (isIdle())
        emit drained();
}

void LineProtocol::framingChangedBy(const std::string& command) {
    // M1100 switches the firmware's framing right after its own ok (docs/protocol.md): the
    // replies after this one come in the new framing, and so must the lines.
    if (command == DELTA_PROTOCOL_M_STRONG_FRAMING " S0") {
        crcActive_ = crcLines_ = false;
    } else if (command == DELTA_PROTOCOL_M_STRONG_FRAMING " S1" && info_.crc16) {
        crcActive_ = crcLines_ = true;
        plainOksInRow_ = 0;
    }
}

void LineProtocol::finish(const Entry& e, bool accepted, const QString& error, bool takeLines) {
    CommandReply reply;
    reply.id = e.id;
    reply.accepted = accepted;
    reply.error = error;
    if (takeLines) {
        reply.lines = pendingLines_;
        pendingLines_.clear();
    }
    if (e.id != 0)
        emit replied(reply);
}

void LineProtocol::onReplyTimeout() {
    if (state_ != State::Ready || sent_.empty())
        return;
    if (plannerFree_ == 0 && (acked_ == nextNumber_ - 1 || info_.rxBufferBytes > 0)) {
        // The last ok said the planner was full: the firmware may be working through long moves,
        // the lines it has not confirmed waiting in its receive buffer until a command slot frees;
        // that is no dead link. Or the oks that would have said it emptied were lost on the wire,
        // and then nothing would ever come again (a job stalled on its last lines this way). So
        // probe, without counting towards a dead link: write again what it has not confirmed, or
        // else its last line, which CRC framing answers with an ok without running it. A firmware
        // that is truly busy reads the copy once a slot frees. So that copies cannot pile up in its
        // receive buffer: until the next ok, one probe when unconfirmed lines are in that buffer
        // already (the byte budget leaves room for one copy), kMaxPlannerProbes when only the last
        // line is repeated.
        // A live firmware's planner frees a slot within the planned time of the moves in it (the
        // last ones answered, pendingRunS()), and then the next ok comes: silence
        // beyond that, with the probes unanswered, is a dead link (an unplugged board behind a
        // port that stays open, a pty whose other side hung up unseen), not a busy robot.
        if (heard_.elapsed() >= pendingBoundMs()) {
            ++stats_.timeouts;
            emit linkDead(QStringLiteral("no reply from the firmware for %1 s on %2 while its planner was full: %3 "
                                         "lines without their ok; they and the moves planned were to take %4 s (the "
                                         "bound: %5 s)")
                              .arg(heard_.elapsed() / 1000.0, 0, 'f', 1)
                              .arg(transport_->description())
                              .arg(sent_.size())
                              .arg(pendingRunS(), 0, 'f', 1)
                              .arg(pendingBoundMs() / 1000.0, 0, 'f', 1));
            return;
        }
        const int most = acked_ == nextNumber_ - 1 ? kMaxPlannerProbes : 1;
        if (plannerProbes_ < most) {
            ++plannerProbes_;
            ++stats_.plannerProbes;
            repeatUnconfirmed(QStringLiteral("no reply within %1 ms, the planner full").arg(opt_.replyTimeoutMs));
        }
        replyTimer_.start(replyWaitMs());
        return;
    }
    ++stats_.timeouts;
    shrinkWindow();
    ++timeoutsInRow_;
    if (heard_.elapsed() >= qint64(opt_.replyTimeoutMs) * opt_.maxTimeouts) {
        emit linkDead(QStringLiteral("no reply from the firmware for %1 s on %2%3")
                          .arg(heard_.elapsed() / 1000.0, 0, 'f', 1)
                          .arg(transport_->description())
                          .arg(stats_.droppedReplies > 0
                                   ? QStringLiteral(" (%1 of its lines unreadable or in the wrong framing so far)")
                                         .arg(stats_.droppedReplies)
                                   : QString()));
        return;
    }
    repeatUnconfirmed(QStringLiteral("no reply within %1 ms").arg(opt_.replyTimeoutMs));
    replyTimer_.start(replyWaitMs());
}

void LineProtocol::repeatUnconfirmed(const QString& why) {
    // Whatever Resend or framing refusal was expected is moot: the copies start over.
    staleResends_ = 0;
    resendOkPending_ = false;
    framingLast_ = -1;
    // End any partial line the firmware holds, then repeat what it has not confirmed.
    writeRaw("\n", false);
    rewind(why);
    pump();
}

} // namespace delta::device
