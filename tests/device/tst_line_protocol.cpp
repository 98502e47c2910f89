// Tests of the line protocol client against the in-process simulated robot (real firmware core and
// plant): handshake and CRC negotiation, windowing, refusals, replies, faults on the wire; and
// against a plain Marlin-style peer written here (no capabilities) for the one-line fallback.
#include "device/line_protocol.h"
#include "device/sim_transport.h"

#include <QElapsedTimer>
#include <QRandomGenerator>
#include <QSignalSpy>
#include <QTest>

#include <memory>

using namespace delta::device;

namespace {

// A plain Marlin-style firmware on a byte pipe: numbered lines with XOR checksums, Resend on a bad
// line, a bare "ok" (no N, no B) after each line; no capabilities. Replies come from the event
// loop, a little later, like a real device; it counts how many lines were ever waiting at once.
class MarlinPeer : public Transport {
public:
    Result open() override {
        open_ = true;
        return Result::success();
    }
    void close() override { open_ = false; }
    bool isOpen() const override { return open_; }
    QString description() const override { return QStringLiteral("marlin peer"); }
    void write(const QByteArray& bytes) override {
        for (char c : bytes) {
            if (c != '\n') {
                line_ += c;
                continue;
            }
            const QByteArray l = line_.trimmed();
            line_.clear();
            if (l.isEmpty())
                continue;
            ++waiting_;
            maxWaiting_ = std::max(maxWaiting_, waiting_);
            QTimer::singleShot(1, this, [this, l] { answer(l); });
        }
    }
    int maxWaiting_ = 0;
    QStringList executed;
    bool sawCrc = false;

private:
    void reply(const QByteArray& s) { emit dataReceived(s + "\n"); }
    void answer(const QByteArray& l) {
        --waiting_;
        QByteArray cmd = l;
        if (l.startsWith('N')) {
            const int star = l.lastIndexOf('*');
            if (l.contains('^'))
                sawCrc = true;
            if (star < 0) {
                reply("Error:No Checksum with line number, Last Line: " + QByteArray::number(last_));
                reply("Resend: " + QByteArray::number(last_ + 1));
                reply("ok");
                return;
            }
            const int sp = l.indexOf(' ');
            const long n = l.mid(1, sp - 1).toLong();
            const int cs = l.mid(star + 1).toInt();
            if (cs != xorChecksum(std::string_view(l.constData(), std::size_t(star)))) {
                reply("Error:checksum mismatch, Last Line: " + QByteArray::number(last_));
                reply("Resend: " + QByteArray::number(last_ + 1));
                reply("ok");
                return;
            }
            cmd = l.mid(sp + 1, star - sp - 1).trimmed();
            if (!cmd.startsWith("M110") && n != last_ + 1) {
                reply("Error:Line Number is not Last Line Number+1, Last Line: " + QByteArray::number(last_));
                reply("Resend: " + QByteArray::number(last_ + 1));
                reply("ok");
                return;
            }
            last_ = n;
        }
        if (cmd.startsWith("M110")) {
            const int at = cmd.indexOf('N');
            if (at >= 0)
                last_ = cmd.mid(at + 1).toLong();
        } else if (cmd == "M115") {
            reply("FIRMWARE_NAME:Marlin 2.1.2 (Github) SOURCE_CODE_URL:github.com/MarlinFirmware/Marlin "
                  "PROTOCOL_VERSION:1.0 MACHINE_TYPE:Delta EXTRUDER_COUNT:1");
        } else {
            executed << QString::fromLatin1(cmd);
        }
        reply("ok");
    }

    bool open_ = false;
    QByteArray line_;
    long last_ = 0;
    int waiting_ = 0;
};

// Another transport seen through a wire of our own: opening and closing go to it; what it receives
// passes through incoming() and what is written through outgoing() (unchanged by default).
class RelayTransport : public Transport {
public:
    RelayTransport(Transport* inner, QString what) : inner_(inner), what_(std::move(what)) {
        connect(inner_, &Transport::dataReceived, this, [this](const QByteArray& b) {
            const QByteArray in = incoming(b);
            if (!in.isEmpty())
                emit dataReceived(in);
        });
    }
    Result open() override { return inner_->open(); }
    void close() override { inner_->close(); }
    bool isOpen() const override { return inner_->isOpen(); }
    QString description() const override { return what_ + QLatin1Char(' ') + inner_->description(); }
    void write(const QByteArray& bytes) override { inner_->write(outgoing(bytes)); }

protected:
    virtual QByteArray incoming(const QByteArray& bytes) { return bytes; }
    virtual QByteArray outgoing(const QByteArray& bytes) { return bytes; }

private:
    Transport* inner_;
    QString what_;
};

// Passes bytes to and from another transport, corrupting and dropping some (seeded).
class FaultyTransport : public RelayTransport {
public:
    FaultyTransport(Transport* inner, double corrupt, double drop, quint32 seed)
        : RelayTransport(inner, QStringLiteral("faulty")), corrupt_(corrupt), drop_(drop), rng_(seed) {}
    bool enabled = false;
    int faults = 0;

protected:
    QByteArray incoming(const QByteArray& bytes) override { return mangle(bytes); }
    QByteArray outgoing(const QByteArray& bytes) override { return mangle(bytes); }

private:
    QByteArray mangle(const QByteArray& in) {
        if (!enabled)
            return in;
        QByteArray out;
        out.reserve(in.size());
        for (char c : in) {
            const double u = rng_.generateDouble();
            if (u < drop_) {
                ++faults;
                continue;
            }
            if (u < drop_ + corrupt_ && c != char(0x85)) {
                ++faults;
                // A flipped bit anywhere except bit 0 of a digit: that could turn a line's own
                // M110/M113 into an emergency code the firmware acts on before any check.
                c = char(c ^ 0x20);
            }
            out += c;
        }
        return out;
    }
    double corrupt_, drop_;
    QRandomGenerator rng_;
};

// Passes bytes to and from another transport, dropping oks at the end of a stream: of the oks for
// line `lastN` (the firmware sends one such ok per line it finishes after it has received the last
// one), the first passes and the next `drop` are lost on the wire. Everything else passes.
class FinalOkEater : public RelayTransport {
public:
    FinalOkEater(Transport* inner, int drop) : RelayTransport(inner, QStringLiteral("ok-eating")), drop_(drop) {}
    long lastN = -1;
    QStringList passed, eaten; // the oks for lastN

protected:
    QByteArray incoming(const QByteArray& bytes) override {
        QByteArray out;
        const QByteArray final = "ok N" + QByteArray::number(qlonglong(lastN)) + ' ';
        for (char c : bytes) {
            line_ += c;
            if (c != '\n')
                continue;
            if (lastN > 0 && line_.startsWith(final)) {
                const bool eat = !passed.isEmpty() && eaten.size() < drop_;
                (eat ? eaten : passed) << QString::fromLatin1(line_.trimmed());
                if (!eat)
                    out += line_;
            } else {
                out += line_;
            }
            line_.clear();
        }
        return out;
    }

private:
    int drop_;
    QByteArray line_;
};

// Passes bytes to and from another transport until `mute`: then nothing passes either way, the
// port staying open (a board that lost power behind its USB-serial adapter). Notes when the
// last byte came, and whether an ok said the planner was full (P0).
class MutableTransport : public RelayTransport {
public:
    explicit MutableTransport(Transport* inner) : RelayTransport(inner, QStringLiteral("mutable")) { last.start(); }
    bool mute = false;
    bool plannerFull = false; // the latest ok had P0
    QElapsedTimer last;       // since the last byte that came

protected:
    QByteArray incoming(const QByteArray& bytes) override {
        if (mute)
            return {};
        last.start();
        for (char c : bytes) {
            line_ += c;
            if (c != '\n')
                continue;
            if (line_.startsWith("ok"))
                plannerFull = line_.contains(" P0 ") || line_.trimmed().endsWith(" P0");
            line_.clear();
        }
        return bytes;
    }
    QByteArray outgoing(const QByteArray& bytes) override { return mute ? QByteArray() : bytes; }

private:
    QByteArray line_;
};

SimTransport::Options instantSim() {
    SimTransport::Options o;
    o.config.instantMotion = true;
    return o;
}

// Opens `link`, begins the protocol's handshake over it and waits up to 5 s for it to be done (LineProtocol::ready);
// with `sim` and `executed`, every line the simulated firmware executes from then on is added to `executed`.
bool handshake(Transport& link, LineProtocol& proto, SimTransport* sim = nullptr, QStringList* executed = nullptr) {
    QSignalSpy ready(&proto, &LineProtocol::ready);
    if (!link.open())
        return false;
    if (sim && executed)
        sim->robot()->setExecutedLineHandler(
            [executed](const std::string& l) { *executed << QString::fromStdString(l); });
    proto.begin();
    return QTest::qWaitFor([&] { return !ready.isEmpty(); }, 5000) && ready.count() == 1;
}

} // namespace

class TstLineProtocol : public QObject {
    Q_OBJECT
private slots:
    void handshakeNegotiatesCrc() {
        SimTransport sim;
        LineProtocol proto(&sim);
        QVERIFY(handshake(sim, proto));
        QVERIFY(proto.firmware().isDeltaStudio());
        QVERIFY(proto.firmware().advancedOk);
        QVERIFY(proto.firmware().crc16);
        QVERIFY(proto.firmware().jogCancelByte);
        QCOMPARE(proto.firmware().protocolVersion, QStringLiteral("1"));
        QVERIFY(proto.crcActive());
        QVERIFY2(proto.capacity() >= 2, qPrintable(QString::number(proto.capacity())));
    }

    void refusalCarriesTheFirmwaresReason() {
        SimTransport sim;
        LineProtocol proto(&sim);
        QSignalSpy replies(&proto, &LineProtocol::replied);
        QVERIFY(handshake(sim, proto));
        const quint64 move = proto.send(QStringLiteral("G1 X0 Y0 Z100 F600"));
        const quint64 where = proto.send(QStringLiteral("M114"));
        QTRY_COMPARE_WITH_TIMEOUT(replies.count(), 2, 5000);
        const auto first = replies.at(0).at(0).value<CommandReply>();
        const auto second = replies.at(1).at(0).value<CommandReply>();
        QCOMPARE(first.id, move);
        QVERIFY(!first.accepted);
        QVERIFY2(first.error.contains(QLatin1String("not homed")), qPrintable(first.error));
        QCOMPARE(second.id, where);
        QVERIFY(second.accepted);
        QVERIFY2(!second.lines.isEmpty() && second.lines.first().startsWith(QLatin1String("X:")),
                 qPrintable(second.lines.join('|')));
    }

    void traceSamplesAreNotACommandsReply() {
        SimTransport sim;
        LineProtocol proto(&sim);
        QSignalSpy replies(&proto, &LineProtocol::replied);
        QSignalSpy received(&proto, &LineProtocol::received);
        QVERIFY(handshake(sim, proto));
        QVERIFY(proto.firmware().trace);
        proto.send(QStringLiteral("M1109 S200"));
        const quint64 dwell = proto.send(QStringLiteral("G4 P300"));
        proto.send(QStringLiteral("M1109 S0"));
        QTRY_COMPARE_WITH_TIMEOUT(replies.count(), 3, 5000);
        const auto reply = replies.at(1).at(0).value<CommandReply>();
        QCOMPARE(reply.id, dwell);
        QVERIFY(reply.accepted);
        for (const QString& l : reply.lines)
            QVERIFY2(!l.startsWith(QLatin1String("TR")), qPrintable(reply.lines.join('|')));
        // The samples taken during the 300 ms dwell did arrive, as received lines.
        int samples = 0;
        for (const auto& args : received)
            samples += args.at(0).toString().startsWith(QLatin1String("TR")) ? 1 : 0;
        QVERIFY2(samples >= 20, qPrintable(QString::number(samples)));
    }

    void streamsWithinTheWindowInOrder() {
        SimTransport sim(instantSim());
        LineProtocol proto(&sim);
        QStringList executed;
        QVERIFY(handshake(sim, proto, &sim, &executed));
        executed.clear();
        QStringList sent;
        int maxInFlight = 0, accepted = 0;
        std::size_t maxUnconfirmed = 0;
        connect(&proto, &LineProtocol::replied, this, [&](const CommandReply& r) { accepted += r.accepted; });
        for (int i = 0; i < 300; ++i) {
            const QString c = QStringLiteral("M280 P0 S%1").arg(i % 181);
            sent << c;
            QVERIFY(proto.send(c));
        }
        QElapsedTimer t;
        t.start();
        while (!proto.isIdle() && t.elapsed() < 20000) {
            maxInFlight = std::max(maxInFlight, proto.inFlightCount());
            maxUnconfirmed = std::max(maxUnconfirmed, proto.unconfirmedBytes());
            QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
        }
        QVERIFY(proto.isIdle());
        QCOMPARE(accepted, 300);
        QCOMPARE(executed, sent);
        // The firmware reports its receive buffer: the window is in bytes, at most half of it
        // unconfirmed, and lines wait there beyond the command buffer.
        const int rx = proto.firmware().rxBufferBytes;
        QVERIFY2(rx >= 255, qPrintable(QString::number(rx)));
        QVERIFY(proto.byteBudget() <= std::size_t(rx) / 2);
        QVERIFY2(maxUnconfirmed <= proto.byteBudget(),
                 qPrintable(QStringLiteral("%1 > %2").arg(maxUnconfirmed).arg(proto.byteBudget())));
        QVERIFY2(
            maxInFlight > proto.capacity(),
            qPrintable(QStringLiteral("%1 lines in flight, command buffer %2").arg(maxInFlight).arg(proto.capacity())));
        QCOMPARE(proto.stats().linesResent, std::uint64_t(0));
    }

    void plainMarlinGetsOneLineInFlight() {
        MarlinPeer peer;
        LineProtocol proto(&peer);
        QVERIFY(handshake(peer, proto));
        QVERIFY(!proto.firmware().isDeltaStudio());
        QVERIFY(!proto.crcActive());
        peer.maxWaiting_ = 0;
        QStringList sent;
        for (int i = 0; i < 50; ++i) {
            sent << QStringLiteral("G1 X%1").arg(i);
            proto.send(sent.back());
        }
        QTRY_VERIFY_WITH_TIMEOUT(proto.isIdle(), 5000);
        QCOMPARE(peer.executed, sent);
        QCOMPARE(peer.maxWaiting_, 1);
        QVERIFY(!peer.sawCrc);
    }

    void recoversFromCorruptAndDroppedBytes() {
        SimTransport sim(instantSim());
        FaultyTransport faulty(&sim, 0.004, 0.002, 12345);
        LineProtocol::Options o;
        o.replyTimeoutMs = 400;
        LineProtocol proto(&faulty, o);
        QStringList executed;
        QVERIFY(handshake(faulty, proto, &sim, &executed));
        QVERIFY(proto.crcActive());
        executed.clear();
        faulty.enabled = true;
        QStringList sent;
        for (int i = 0; i < 400; ++i) {
            sent << QStringLiteral("M280 P0 S%1").arg(i % 181);
            proto.send(sent.back());
        }
        QTRY_VERIFY_WITH_TIMEOUT(proto.isIdle(), 60000);
        QVERIFY2(faulty.faults > 20, qPrintable(QString::number(faulty.faults)));
        QVERIFY(proto.stats().resendRequests + proto.stats().timeouts > 0);
        QCOMPARE(executed.size(), sent.size());
        QCOMPARE(executed, sent);
    }

    void lostOksAfterAFullPlannerDoNotStallTheStream() {
        // A job stalled for good on its last lines this way (e2e/tst_streaming, faulty link): the
        // last ok that came said the planner was full, the oks after it were lost, and the reply
        // timeout kept waiting for a planner that had long emptied. The client must probe.
        SimTransport sim(instantSim());
        FinalOkEater eater(&sim, 3);
        LineProtocol::Options o;
        o.replyTimeoutMs = 300;
        LineProtocol proto(&eater, o);
        QStringList executed;
        QVERIFY(handshake(eater, proto, &sim, &executed));
        QVERIFY(proto.crcActive());
        QVERIFY(proto.send(QStringLiteral("G28")));
        QTRY_VERIFY_WITH_TIMEOUT(proto.isIdle(), 10000);
        executed.clear();
        constexpr int kLines = 40;
        eater.lastN = proto.confirmedLineNumber() + kLines;
        QStringList sent;
        for (int i = 0; i < kLines; ++i) {
            sent << QStringLiteral("G1 X%1 Y0 Z250 F6000").arg(i % 2 ? 5 : -5);
            QVERIFY(proto.send(sent.back()));
        }
        QTRY_VERIFY_WITH_TIMEOUT(proto.isIdle(), 10000);
        const QString oks = (eater.passed + eater.eaten).join(QLatin1String(" | "));
        QVERIFY2(!eater.passed.isEmpty() && eater.passed.first().contains(QLatin1String(" P0 ")),
                 qPrintable(oks)); // the planner was full
        QCOMPARE(eater.eaten.size(), 3);
        QVERIFY2(proto.stats().plannerProbes >= 1, qPrintable(oks));
        QCOMPARE(proto.stats().timeouts, std::uint64_t(0)); // probes do not count towards a dead link
        QCOMPARE(executed, sent);                           // nothing run twice by the probe
    }

    void aSilentLinkWithThePlannerFullIsDeadAfterThePlannedTime() {
        // The last ok said the planner is full, then nothing comes any more: no ok is due before
        // a planned move ends, so the silence is allowed the reply timeouts (6 x 300 ms here) plus
        // twice the planned time of the lines without their ok, and no more (it once was allowed
        // for ever: `deltactl run` hung on a link that went quiet). Long moves (10 mm at 0.5 mm/s:
        // 20 s each, 0.5 s of wall time in the instant sim) keep the planner full.
        SimTransport sim(instantSim());
        MutableTransport link(&sim);
        LineProtocol::Options o;
        o.replyTimeoutMs = 300;
        LineProtocol proto(&link, o);
        QVERIFY(handshake(link, proto));
        QVERIFY(proto.send(QStringLiteral("G28")));
        QTRY_VERIFY_WITH_TIMEOUT(proto.isIdle(), 10000);
        constexpr double kRunS = 0.2; // as the sender planned each line (not the moves' 20 s: the bound follows it)
        for (int i = 0; i < 30; ++i)
            QVERIFY(proto.send(QStringLiteral("G1 X%1 Y0 Z250 F30").arg(i % 2 ? 5 : -5), kRunS));
        QTRY_VERIFY_WITH_TIMEOUT(link.plannerFull && proto.inFlightCount() > 0, 10000);
        link.mute = true;
        const int waiting = proto.inFlightCount();
        const qint64 bound = proto.pendingBoundMs();
        // The lines without their ok, and the moves answered that the full planner holds.
        const double pending = proto.pendingRunS();
        QVERIFY2(pending > kRunS * waiting, qPrintable(QString::number(pending)));
        QCOMPARE(bound, qint64(6 * 300 + 1000 * LineProtocol::kPendingRunMargin * pending));
        qint64 silentMs = -1;
        QString why;
        connect(&proto, &LineProtocol::linkDead, this, [&](const QString& w) {
            silentMs = link.last.elapsed();
            why = w;
        });
        QTRY_VERIFY_WITH_TIMEOUT(silentMs >= 0, int(bound) + 5000);
        const QString when = QStringLiteral("dead after %1 ms of silence, bound %2 ms").arg(silentMs).arg(bound);
        QVERIFY2(silentMs >= bound, qPrintable(when));
        QVERIFY2(silentMs <= bound + o.replyTimeoutMs + 2000, qPrintable(when));
        QVERIFY2(why.contains(QLatin1String("planner was full")) && why.contains(QString::number(waiting)),
                 qPrintable(why));
        qInfo("%d lines without their ok, %.1f s planned: dead after %lld ms of silence (bound %lld ms): %s", waiting,
              proto.pendingRunS(), silentMs, bound, qPrintable(why));
    }

    void emergencyGoesAheadOfQueuedLines() {
        SimTransport sim(instantSim());
        LineProtocol proto(&sim);
        QSignalSpy replies(&proto, &LineProtocol::replied);
        QVERIFY(handshake(sim, proto));
        for (int i = 0; i < 40; ++i)
            proto.send(QStringLiteral("M280 P0 S%1").arg(i));
        const int written = proto.inFlightCount();
        QVERIFY(written < 40);
        proto.emergency(Emergency::QuickStop);
        QVERIFY(proto.queuedCount() == 0);
        QTRY_VERIFY_WITH_TIMEOUT(proto.isIdle(), 5000);
        int cancelled = 0;
        for (const auto& args : replies)
            cancelled += args.at(0).value<CommandReply>().error == QLatin1String("cancelled");
        QCOMPARE(cancelled, 40 - written);
        // The link still works afterwards.
        replies.clear();
        proto.send(QStringLiteral("M114"));
        QTRY_COMPARE_WITH_TIMEOUT(replies.count(), 1, 5000);
        QVERIFY(replies.at(0).at(0).value<CommandReply>().accepted);
    }

    void tooLongOrFramingCharactersAreRefused() {
        SimTransport sim;
        LineProtocol proto(&sim);
        QCOMPARE(proto.send(QString(90, QLatin1Char('G'))), quint64(0));
        QVERIFY(proto.lastRefusal().contains(QLatin1String("longer")));
        QCOMPARE(proto.send(QStringLiteral("G1 X1*12")), quint64(0));
        QCOMPARE(proto.send(QString()), quint64(0));
    }
};

QTEST_GUILESS_MAIN(TstLineProtocol)
#include "tst_line_protocol.moc"
