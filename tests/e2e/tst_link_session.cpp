// End-to-end: what a session leaves in the firmware when it ends (plain framing, no auto-report, no halt on refusal), checked with a plain sender on deltasim's pty.
#include "deltasim_process.h"

#include "device/robot_session.h"

#include <QElapsedTimer>
#include <QSignalSpy>
#include <QTest>

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

using namespace delta;
using namespace delta::device;

namespace {

bool connectSession(RobotSession& s, const QString& port) {
    QSignalSpy up(&s, &RobotSession::connected);
    if (!s.connectTo(port))
        return false;
    return up.wait(8000) || up.count() == 1;
}

// A plain sender (what socat or Printrun does): raw pty, bare lines, reads whole lines.
class PlainSender {
public:
    explicit PlainSender(const QString& path) {
        fd_ = ::open(path.toLocal8Bit().constData(), O_RDWR | O_NOCTTY | O_NONBLOCK);
        if (fd_ >= 0) {
            termios t{};
            tcgetattr(fd_, &t);
            cfmakeraw(&t);
            tcsetattr(fd_, TCSANOW, &t);
        }
    }
    ~PlainSender() {
        if (fd_ >= 0)
            ::close(fd_);
    }
    bool isOpen() const { return fd_ >= 0; }
    void write(const QByteArray& bytes) { (void)!::write(fd_, bytes.constData(), std::size_t(bytes.size())); }
    // Every line read within `ms`.
    QStringList read(int ms) {
        QElapsedTimer t;
        t.start();
        QStringList lines;
        while (t.elapsed() < ms) {
            char buf[512];
            const ssize_t n = ::read(fd_, buf, sizeof buf);
            if (n > 0) {
                for (ssize_t i = 0; i < n; ++i) {
                    if (buf[i] == '\n') {
                        lines << QString::fromLatin1(partial_).trimmed();
                        partial_.clear();
                    } else {
                        partial_ += buf[i];
                    }
                }
            } else {
                QTest::qWait(10);
            }
        }
        return lines;
    }

private:
    int fd_ = -1;
    QByteArray partial_;
};

} // namespace

class TstLinkSession : public QObject {
    Q_OBJECT
private slots:
    void endingASessionLeavesThePlainFirmware() {
        DeltasimProcess sim;
        QString error;
        QVERIFY2(sim.start({QStringLiteral("--instant")}, &error), qPrintable(error));
        {
            RobotSession session(RobotProfile::thesisPrototype());
            QVERIFY(connectSession(session, sim.linkPath()));
            QVERIFY(session.protocol()->crcActive());
            QVERIFY(session.firmware().autoreportPos && session.firmware().haltOnRefusal);
            QTRY_VERIFY_WITH_TIMEOUT(session.protocol()->isIdle(), 5000);
            QVERIFY(session.sendTracked(QStringLiteral("M1107 S1")) != 0);  // as a job arms it
            const Result r = session.disconnectFromRobot();
            QVERIFY2(r, qPrintable(r.message()));
            QCOMPARE(r.message(), QStringLiteral("firmware restored: M1107 S0, M154 S0, M1100 S0"));
            QCOMPARE(session.state(), RobotState::Disconnected);
        }
        const QStringList ran = sim.executedLines();
        QVERIFY2(ran.endsWith(QStringLiteral("M1100 S0")), qPrintable(ran.join(QLatin1Char('|'))));

        // A plain sender now: bare lines run, replies have no CRC, no position reports arrive
        // unasked (M154 was 1 s), and a refused line does not halt the next one (M1107 off).
        PlainSender plain(sim.linkPath());
        QVERIFY(plain.isOpen());
        plain.read(300);  // anything still on the wire from the session
        plain.write("M114\nG1 X0 Y0 Z50\nM280 P0 S45\n");
        const QStringList lines = plain.read(2500);
        const QString all = lines.join(QLatin1Char('|'));
        QCOMPARE(lines.filter(QRegularExpression(QStringLiteral("^ok N\\d+ P\\d+ B\\d+$"))).size(), 3);
        QCOMPARE(lines.filter(QStringLiteral("X:")).size(), 1);
        QVERIFY2(!all.contains(QLatin1Char('^')) && !all.contains(QLatin1String("CRC framing")), qPrintable(all));
        QVERIFY2(lines.contains(QStringLiteral("Error:not homed: send G28")), qPrintable(all));
        QTRY_VERIFY_WITH_TIMEOUT(sim.executedLines().endsWith(QStringLiteral("M280 P0 S45")), 3000);
    }
};

QTEST_GUILESS_MAIN(TstLinkSession)
#include "tst_link_session.moc"
