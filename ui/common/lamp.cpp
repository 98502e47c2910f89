// Lamp: paints a filled circle and its label.
#include "ui/common/lamp.h"

#include <QPainter>

namespace delta::ui {

Lamp::Lamp(const QString& label, QWidget* parent) : QWidget(parent), label_(label) {
    setSizePolicy(QSizePolicy::Preferred, QSizePolicy::Fixed);
}

void Lamp::setOn(bool on) {
    if (on == on_ && known_)
        return;
    on_ = on;
    known_ = true;
    setToolTip(QString());
    update();
}

void Lamp::setUnknown() {
    if (!known_)
        return;
    known_ = false;
    setToolTip(tr("not reported yet"));
    update();
}

void Lamp::setColors(QColor on, QColor off) {
    onColor_ = on;
    offColor_ = off;
    update();
}

QSize Lamp::sizeHint() const {
    const int h = fontMetrics().height();
    return {h + 6 + fontMetrics().horizontalAdvance(label_), h + 4};
}

void Lamp::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.setRenderHint(QPainter::Antialiasing);
    const int d = fontMetrics().height() - 2;
    const QRect dot(1, (height() - d) / 2, d, d);
    p.setPen(QPen(QColor(0x30, 0x30, 0x30), 1));
    if (known_)
        p.setBrush(on_ ? onColor_ : offColor_);
    else
        p.setPen(QPen(QColor(0x90, 0x90, 0x90), 1, Qt::DashLine));
    p.drawEllipse(dot);
    p.setPen(palette().color(QPalette::WindowText));
    p.drawText(QRect(d + 6, 0, width() - d - 6, height()), Qt::AlignVCenter | Qt::AlignLeft, label_);
}

} // namespace delta::ui
