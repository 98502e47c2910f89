// ScreenshotTour (a docs tool, not part of the product): drives the window through its main states
// (connected and idle, running a job, alarm) and saves a PNG of each.
#pragma once

#include "core/control/pid.h"

#include <QObject>
#include <QPixmap>
#include <QString>
#include <QTimer>

#include <functional>
#include <vector>

namespace delta::ui {

class MainWindow;
class CalibrationPanel;
class PidPanel;
class ContourReportPanel;

class ScreenshotTour : public QObject {
    Q_OBJECT
public:
    ScreenshotTour(MainWindow* window, QString directory, QObject* parent = nullptr);

public slots:
    void start();

signals:
    void done(bool ok);

private:
    struct Step {
        QString name;
        std::function<void()> action;
        std::function<bool()> ready; // polled until true or the timeout
        int timeoutMs;
    };
    void next();
    void poll();
    void save(const QString& file, const QString& dockName);
    void write(const QPixmap& shot, const QString& path);
    PidPanel* pid() const;
    ContourReportPanel* report() const;
    CalibrationPanel* calibration() const;
    void raiseDock(const QString& name);
    void pidGains(const delta::control::PidGains& gains);

    MainWindow* window_;
    QString directory_;
    std::vector<Step> steps_;
    std::size_t current_ = 0;
    QTimer poll_;
    qint64 stepStartMs_ = 0;
    bool failed_ = false;
};

} // namespace delta::ui
