// ConnectionPanel: choose a port (with refresh) and baud, connect or disconnect, firmware
// information, clear errors.
#pragma once

#include <QList>
#include <QWidget>

class QAction;
class QComboBox;
class QLabel;
class QPushButton;

namespace delta::device {
class RobotSession;
}

namespace delta::ui {

class ConnectionPanel : public QWidget {
    Q_OBJECT
public:
    explicit ConnectionPanel(device::RobotSession* session, QWidget* parent = nullptr);

    // Connect/disconnect and clear-alarm, for the Robot menu and the tool bar.
    QList<QAction*> menuActions() const;
    QList<QAction*> toolBarActions() const;
    QAction* connectAction() const { return connect_; }
    QAction* clearAlarmAction() const { return clearAlarm_; }

    // The port id selected ("sim" for the in-process simulated robot) and the baud rate.
    QString selectedPort() const;
    int selectedBaud() const;
    void selectPort(const QString& id);
    // Last port and baud rate from QSettings; on a first start the simulated robot.
    void loadSettings();
    void saveSettings() const;
    // Simulated seconds per wall-clock second for the in-process simulated robot (tests,
    // screenshots).
    void setSimulationSpeed(double factor) { simulationSpeed_ = factor > 0 ? factor : 1.0; }

public slots:
    void refreshPorts();
    void toggleConnection();

private:
    void updateState();

    device::RobotSession* session_;
    QComboBox* ports_;
    QComboBox* baud_;
    QPushButton* refresh_;
    QPushButton* connectButton_;
    QPushButton* clearButton_;
    QLabel* status_;
    QLabel* firmware_;
    QLabel* error_;
    QAction* connect_;
    QAction* clearAlarm_;
    QAction* refreshAction_;
    double simulationSpeed_ = 1.0;
};

} // namespace delta::ui
