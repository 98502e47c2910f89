// Jog panel against the in-process simulated robot: keys move by the step, the focus rule,
// auto-repeat ignored, release stops a held jog, a held key moves like the held button, refusals
// shown.
#include "device/robot_session.h"
#include "device/sim_transport.h"
#include "ui/common/lamp.h"
#include "ui/jog/jog_panel.h"

#include <QApplication>
#include <QElapsedTimer>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QSlider>
#include <QStandardPaths>
#include <QTest>
#include <QVBoxLayout>

using namespace delta;
using State = device::RobotState;

class TstJogPanel : public QObject {
    Q_OBJECT

private:
    std::unique_ptr<device::RobotSession> session_;
    std::unique_ptr<QWidget> window_;
    ui::JogPanel* panel_ = nullptr;
    QLineEdit* editor_ = nullptr;

    // Idle, and the reported position has stopped changing (reports arrive periodically, so a
    // fresh one is asked for until two in a row agree).
    bool waitIdle(int timeoutMs = 20000) {
        if (!QTest::qWaitFor([this] { return session_->state() == State::Idle; }, timeoutMs))
            return false;
        Eigen::Vector3d last = pos();
        for (int i = 0; i < 40; ++i) {
            QSignalSpy spy(session_.get(), &device::RobotSession::positionChanged);
            session_->requestPosition();
            if (!spy.wait(2000))
                return false;
            QTest::qWait(100);
            const Eigen::Vector3d now = pos();
            if ((now - last).norm() < 0.005 && i > 0)
                return session_->state() == State::Idle;
            last = now;
        }
        return false;
    }
    static QWidget* focused() { return QApplication::focusWidget(); }
    Eigen::Vector3d pos() const {
        const device::RobotPosition& p = session_->position();
        return {p.xMm, p.yMm, p.zMm};
    }

private slots:
    void initTestCase() {
        QStandardPaths::setTestModeEnabled(true);
        session_ = std::make_unique<device::RobotSession>(RobotProfile::thesisPrototype());
        device::SimTransport::Options options;
        options.speed = 4; // simulated seconds per second: the suite stays short
        QVERIFY(session_->connectTransport(std::make_unique<device::SimTransport>(options)).ok());
        QVERIFY(QTest::qWaitFor([this] { return session_->state() == State::Idle; }, 20000));
        window_ = std::make_unique<QWidget>();
        auto* layout = new QVBoxLayout(window_.get());
        editor_ = new QLineEdit(window_.get());
        panel_ = new ui::JogPanel(session_.get(), RobotProfile::thesisPrototype(), window_.get());
        layout->addWidget(editor_);
        layout->addWidget(panel_);
        window_->show();
        window_->activateWindow();
        QVERIFY(QTest::qWaitForWindowActive(window_.get()));
        // Before homing: the counts are shown, the position is not made up, the switch lamps show
        // what the robot reported (and were unknown until then).
        auto* xyz = panel_->findChild<QLabel*>(QStringLiteral("jogXyz"));
        auto* counts = panel_->findChild<QLabel*>(QStringLiteral("jogCounts"));
        QVERIFY(xyz && counts);
        QVERIFY2(xyz->text().contains(QLatin1String("not homed")) && !xyz->text().contains(QLatin1String("0.00")),
                 qPrintable(xyz->text()));
        QVERIFY2(counts->text().startsWith(QLatin1String("Counts A")) && !counts->text().contains(QStringLiteral("—")),
                 qPrintable(counts->text()));
        const auto lamps = panel_->findChildren<ui::Lamp*>();
        QCOMPARE(lamps.size(), 3);
        QTRY_VERIFY_WITH_TIMEOUT(
            std::all_of(lamps.begin(), lamps.end(), [](const ui::Lamp* l) { return l->isKnown(); }), 5000);
        QVERIFY(session_->home().ok());
        QVERIFY(QTest::qWaitFor([this] { return session_->homed() == device::Homed::Yes; }, 60000));
        QVERIFY(waitIdle());
        QVERIFY2(!xyz->text().contains(QLatin1String("not homed")) && xyz->text().contains(QLatin1String(" mm")),
                 qPrintable(xyz->text()));
        // Start from a point well inside the workspace.
        QVERIFY(session_->moveTo(0, 0, 150, 50).ok());
        QVERIFY(waitIdle());
    }

    void arrowKeyJogsByTheStep_data() {
        QTest::addColumn<int>("key");
        QTest::addColumn<double>("step");
        QTest::addColumn<double>("dx");
        QTest::addColumn<double>("dy");
        QTest::addColumn<double>("dz");
        QTest::newRow("right 1 mm") << int(Qt::Key_Right) << 1.0 << 1.0 << 0.0 << 0.0;
        QTest::newRow("left 10 mm") << int(Qt::Key_Left) << 10.0 << -10.0 << 0.0 << 0.0;
        QTest::newRow("up 0.1 mm") << int(Qt::Key_Up) << 0.1 << 0.0 << 0.1 << 0.0;
        QTest::newRow("down 10 mm") << int(Qt::Key_Down) << 10.0 << 0.0 << -10.0 << 0.0;
        QTest::newRow("page up 1 mm") << int(Qt::Key_PageUp) << 1.0 << 0.0 << 0.0 << 1.0;
        QTest::newRow("page down 10 mm") << int(Qt::Key_PageDown) << 10.0 << 0.0 << 0.0 << -10.0;
    }
    void arrowKeyJogsByTheStep() {
        QFETCH(int, key);
        QFETCH(double, step);
        QFETCH(double, dx);
        QFETCH(double, dy);
        QFETCH(double, dz);
        panel_->setStepMm(step);
        panel_->pad()->setFocus();
        QVERIFY(QTest::qWaitFor([this] { return panel_->pad()->hasFocus(); }, 1000));
        const Eigen::Vector3d before = pos();
        QTest::keyClick(focused(), Qt::Key(key));
        QVERIFY(waitIdle());
        const Eigen::Vector3d moved = pos() - before;
        QVERIFY2((moved - Eigen::Vector3d(dx, dy, dz)).norm() < 0.04, // two encoder counts
                 qPrintable(QStringLiteral("moved %1 %2 %3").arg(moved.x()).arg(moved.y()).arg(moved.z())));
    }

    void keysDoNotJogWhileAnEditorHasFocus() {
        panel_->setStepMm(10);
        editor_->setFocus();
        QVERIFY(QTest::qWaitFor([this] { return editor_->hasFocus(); }, 1000));
        const Eigen::Vector3d before = pos();
        // Delivered like real typing: to whatever has the keyboard focus.
        QTest::keyClick(focused(), Qt::Key_Right);
        QTest::keyClick(focused(), Qt::Key_PageUp);
        QTest::qWait(300);
        QVERIFY((pos() - before).norm() < 0.02);
        QCOMPARE(session_->state(), State::Idle);
    }

    void autoRepeatIsIgnored() {
        panel_->setStepMm(1);
        panel_->pad()->setFocus();
        const Eigen::Vector3d before = pos();
        QTest::keyPress(panel_->pad(), Qt::Key_Right);
        for (int i = 0; i < 5; ++i) {
            QKeyEvent release(QEvent::KeyRelease, Qt::Key_Right, Qt::NoModifier, QString(), true);
            QApplication::sendEvent(panel_->pad(), &release);
            QKeyEvent press(QEvent::KeyPress, Qt::Key_Right, Qt::NoModifier, QString(), true);
            QApplication::sendEvent(panel_->pad(), &press);
        }
        QTest::keyRelease(panel_->pad(), Qt::Key_Right);
        QVERIFY(waitIdle());
        QVERIFY(std::abs((pos() - before).x() - 1.0) < 0.05);
    }

    void releaseStopsAHeldJog() {
        panel_->setStepMm(0); // Hold
        panel_->pad()->setFocus();
        const Eigen::Vector3d before = pos();
        QTest::keyPress(panel_->pad(), Qt::Key_Left);
        QVERIFY(QTest::qWaitFor([&] { return (pos() - before).norm() > 2.0; }, 5000));
        QTest::keyRelease(panel_->pad(), Qt::Key_Left);
        // Stops at once: the jog ends within half a second and the position then stays.
        QVERIFY(QTest::qWaitFor([this] { return session_->state() == State::Idle; }, 500));
        QVERIFY(waitIdle(3000));
        const Eigen::Vector3d stopped = pos();
        QTest::qWait(500);
        QVERIFY(waitIdle(3000));
        QVERIFY((pos() - stopped).norm() < 0.05);
        // And it stopped far short of where a runaway jog would be.
        QVERIFY((stopped - before).norm() < 60);
    }

    // A key held 2 s in Hold mode with X11-style auto-repeat (a release/press pair every 33 ms,
    // half of them marked as auto-repeat, half not: Qt's xcb plugin marks a pair only when the
    // press is already queued behind the release) is one jog and one cancel, and moves as far as
    // the same hold on the button: measured on the simulated robot's reported position.
    void keyHoldJogsLikeTheButton() {
        panel_->setStepMm(0); // Hold
        auto* feed = panel_->findChild<QSlider*>(QStringLiteral("feedSlider"));
        QVERIFY(feed);
        feed->setValue(5); // mm/s; the simulation runs 4x: ~40 mm in a 2 s hold
        QVERIFY(session_->moveTo(-25, 0, 150, 50).ok());
        QVERIFY(waitIdle());
        QStringList sent;
        const QMetaObject::Connection log = connect(session_.get(), &device::RobotSession::consoleLine, this,
                                                    [&sent](bool outgoing, const QString& line) {
                                                        if (outgoing)
                                                            sent << line;
                                                    });
        const auto count = [&sent](const QString& what) {
            return std::count_if(sent.begin(), sent.end(), [&](const QString& l) { return l.contains(what); });
        };
        constexpr int kHoldMs = 2000;

        panel_->pad()->setFocus();
        const Eigen::Vector3d beforeKey = pos();
        QTest::keyPress(panel_->pad(), Qt::Key_Right);
        QElapsedTimer held;
        held.start();
        int repeats = 0;
        while (held.elapsed() < kHoldMs - 33) {
            QTest::qWait(33);
            const bool marked = repeats++ % 2 == 0;
            QKeyEvent release(QEvent::KeyRelease, Qt::Key_Right, Qt::NoModifier, QString(), marked);
            QApplication::sendEvent(panel_->pad(), &release);
            QKeyEvent press(QEvent::KeyPress, Qt::Key_Right, Qt::NoModifier, QString(), marked);
            QApplication::sendEvent(panel_->pad(), &press);
        }
        QTest::qWait(int(std::max<qint64>(0, kHoldMs - held.elapsed())));
        QTest::keyRelease(panel_->pad(), Qt::Key_Right);
        QVERIFY(waitIdle());
        const double byKey = (pos() - beforeKey).x();
        QVERIFY2(repeats > 40, qPrintable(QString::number(repeats)));
        QCOMPARE(count(QStringLiteral("G91")), 1);               // one jog started
        QCOMPARE(count(QStringLiteral("<jog cancel 0x85>")), 1); // one cancel
        QVERIFY2(panel_->lastMessage().isEmpty(), qPrintable(panel_->lastMessage()));

        sent.clear();
        auto* button = panel_->findChild<QPushButton*>(QStringLiteral("jogXMinus"));
        QVERIFY(button);
        const Eigen::Vector3d beforeButton = pos();
        QTest::mousePress(button, Qt::LeftButton);
        QTest::qWait(kHoldMs);
        QTest::mouseRelease(button, Qt::LeftButton);
        QVERIFY(waitIdle());
        const double byButton = -(pos() - beforeButton).x();
        disconnect(log);
        QCOMPARE(count(QStringLiteral("G91")), 1);
        QCOMPARE(count(QStringLiteral("<jog cancel 0x85>")), 1);
        qInfo("2 s hold at 5 mm/s (simulation 4x): key %.2f mm (%d auto-repeat pairs), button %.2f mm", byKey, repeats,
              byButton);
        QVERIFY2(byButton > 10, qPrintable(QString::number(byButton)));
        QVERIFY2(std::abs(byKey - byButton) <= 0.1 * byButton,
                 qPrintable(QStringLiteral("key %1 mm, button %2 mm").arg(byKey).arg(byButton)));
        feed->setValue(20);
    }

    void jogOutsideTheWorkspaceIsRefusedWithTheReason() {
        QVERIFY(session_->moveTo(0, 0, 20, 50).ok());
        QVERIFY(waitIdle());
        panel_->setStepMm(10);
        panel_->pad()->setFocus();
        const Eigen::Vector3d before = pos();
        for (int i = 0; i < 4; ++i) {
            QTest::keyClick(panel_->pad(), Qt::Key_PageDown);
            QVERIFY(waitIdle());
        }
        QVERIFY(pos().z() >= -0.05);
        QVERIFY2(!panel_->lastMessage().isEmpty(), "no reason shown");
        QVERIFY2(panel_->lastMessage().contains(QLatin1String("bed"), Qt::CaseInsensitive),
                 qPrintable(panel_->lastMessage()));
        QVERIFY(pos().z() < before.z());
    }
};

QTEST_MAIN(TstJogPanel)
#include "tst_jog_panel.moc"
