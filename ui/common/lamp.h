// Lamp: a small round indicator (limit switch, connection) with a label.
#pragma once

#include <QColor>
#include <QWidget>

namespace delta::ui {

class Lamp : public QWidget {
    Q_OBJECT
public:
    explicit Lamp(const QString& label, QWidget* parent = nullptr);
    void setOn(bool on); // also makes the state known
    bool isOn() const { return on_; }
    // Nothing reported yet (or no longer valid): drawn hollow and grey, never as 'off'.
    void setUnknown();
    bool isKnown() const { return known_; }
    void setColors(QColor on, QColor off);
    QSize sizeHint() const override;

protected:
    void paintEvent(QPaintEvent* event) override;

private:
    QString label_;
    bool on_ = false;
    bool known_ = false;
    QColor onColor_{0xe0, 0x30, 0x30};
    QColor offColor_{0x40, 0xa0, 0x40};
};

} // namespace delta::ui
