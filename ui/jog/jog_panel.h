// JogPanel: Home, XYZ jog by steps or continuously (buttons and keys), runner jog, feed, gripper,
// live position and switches.
#pragma once

#include "core/profile/robot_profile.h"

#include <Eigen/Core>

#include <QList>
#include <QWidget>

class QAction;
class QButtonGroup;
class QGroupBox;
class QHBoxLayout;
class QLabel;
class QPushButton;
class QSlider;
class QDoubleSpinBox;
class QTimer;
class QToolButton;

namespace delta::device {
class RobotSession;
struct SwitchStates;
} // namespace delta::device

namespace delta::ui {

class Lamp;
class MessageLabel;

// The focusable jog pad. Keys jog only while it has keyboard focus (the focus rule): arrows for
// X/Y, Page Up/Down for Z. A held key is one press and one release: auto-repeated key events are
// ignored, those Qt marks (QKeyEvent::isAutoRepeat) and the release/press pairs X11 auto-repeat
// sends that Qt fails to mark (on xcb it marks a release only when the repeated press is already
// queued behind it; on a busy machine it often is not): a release ends the hold only when no press
// of the same key follows within kRepeatGraceMs. Losing the focus ends it at once.
class JogPad : public QWidget {
    Q_OBJECT
public:
    explicit JogPad(QWidget* parent = nullptr);
    // The axis direction for a key (zero when the key does not jog).
    static Eigen::Vector3d directionForKey(int key);
    // How long a release waits for the press of an unmarked auto-repeat pair [ms].
    static constexpr int kRepeatGraceMs = 60;

signals:
    void jogPressed(const Eigen::Vector3d& direction);
    void jogReleased();

protected:
    void keyPressEvent(QKeyEvent* event) override;
    void keyReleaseEvent(QKeyEvent* event) override;
    void focusInEvent(QFocusEvent* event) override;
    void focusOutEvent(QFocusEvent* event) override;
    void paintEvent(QPaintEvent* event) override;

private:
    void endHold();

    int heldKey_ = 0;
    QTimer* release_; // running: the held key was released, waiting for an auto-repeat press
};

class JogPanel : public QWidget {
    Q_OBJECT
public:
    JogPanel(device::RobotSession* session, const RobotProfile& profile, QWidget* parent = nullptr);

    QList<QAction*> menuActions() const;
    QList<QAction*> toolBarActions() const;
    QAction* homeAction() const { return home_; }
    JogPad* pad() const { return pad_; }

    // 0 for continuous jogging, else the step [mm].
    double stepMm() const;
    void setStepMm(double stepMm);
    double feedMmPerS() const;
    // The last refusal shown to the user (empty when the last command was accepted).
    QString lastMessage() const;

public slots:
    void jogStart(const Eigen::Vector3d& direction);
    void jogEnd();

private:
    void createActions(); // home, gripper open/close
    QHBoxLayout* buildStepRow();
    void buildPad(); // the X/Y cross, the Z column and Home
    QHBoxLayout* buildFeedRow();
    void buildRunnerJog(QToolButton* runnerToggle, QGroupBox* runnerBox); // single runners, folded away
    QHBoxLayout* buildGripRow();
    QHBoxLayout* buildReadouts(); // position fonts and names; returns the limit switch lamps
    QPushButton* jogButton(const QString& text, const Eigen::Vector3d& direction, const QString& name);
    void showResult(bool ok, const QString& message);
    void updatePosition();
    void updateSwitches(const device::SwitchStates& switches);
    void updateState();

    device::RobotSession* session_;
    RobotProfile profile_;
    JogPad* pad_;
    QButtonGroup* steps_;
    QSlider* feed_;
    QLabel* feedLabel_;
    QLabel* xyz_;
    QLabel* counts_;
    MessageLabel* message_;
    QList<Lamp*> switches_;
    QDoubleSpinBox* runnerStep_;
    QList<QPushButton*> motionButtons_;
    QAction* home_;
    QAction* gripOpen_;
    QAction* gripClose_;
    bool continuousActive_ = false;
};

} // namespace delta::ui
