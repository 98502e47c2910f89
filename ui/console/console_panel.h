// ConsolePanel: the lines sent to and received from the robot, a filter, and a command entry with
// history.
#pragma once

#include <QStringList>
#include <QWidget>

class QCheckBox;
class QLineEdit;
class QPlainTextEdit;
class QPushButton;

namespace delta::device {
class RobotSession;
}

namespace delta::ui {

class ConsolePanel : public QWidget {
    Q_OBJECT
public:
    explicit ConsolePanel(device::RobotSession* session, QWidget* parent = nullptr);

    // Lines shown after the filter (for tests and copy).
    QStringList visibleLines() const;
    QLineEdit* commandEdit() const { return entry_; }
    QLineEdit* filterEdit() const { return filter_; }
    static constexpr int kMaxLines = 5000;

public slots:
    void appendLine(bool sent, const QString& text);
    void clear();

protected:
    bool eventFilter(QObject* watched, QEvent* event) override;

private:
    struct Line {
        bool sent;
        QString text;
    };
    bool passes(const Line& line) const;
    void render();
    void sendEntry();

    device::RobotSession* session_;
    QList<Line> lines_;
    QStringList history_;
    int historyPos_ = 0;
    QPlainTextEdit* view_;
    QLineEdit* filter_;
    QCheckBox* hideReports_;
    QLineEdit* entry_;
    QPushButton* send_;
};

} // namespace delta::ui
