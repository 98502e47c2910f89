// MessageLabel: fits the message into its fixed number of wrapped lines by dropping words from the
// end.
#include "ui/common/message_label.h"

#include <QEvent>
#include <QFontMetrics>

namespace delta::ui {

MessageLabel::MessageLabel(int lines, QWidget* parent) : QLabel(parent), lines_(std::max(1, lines)) {
    setWordWrap(true);
    setTextFormat(Qt::PlainText);
    setAlignment(Qt::AlignLeft | Qt::AlignTop);
    setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Fixed);
    setFixedHeight(fontMetrics().lineSpacing() * lines_ + contentsMargins().top() + contentsMargins().bottom() + 2);
}

QSize MessageLabel::sizeHint() const {
    return {80, height()};
}
QSize MessageLabel::minimumSizeHint() const {
    return {20, height()};
}

void MessageLabel::setMessage(const QString& text) {
    message_ = text;
    refit();
}

void MessageLabel::resizeEvent(QResizeEvent* event) {
    QLabel::resizeEvent(event);
    refit();
}

void MessageLabel::changeEvent(QEvent* event) {
    QLabel::changeEvent(event);
    if (event->type() == QEvent::FontChange) {
        setFixedHeight(fontMetrics().lineSpacing() * lines_ + contentsMargins().top() + contentsMargins().bottom() + 2);
        refit();
    }
}

void MessageLabel::refit() {
    const QFontMetrics fm(font());
    const int width = std::max(20, contentsRect().width());
    const int maxHeight = fm.lineSpacing() * lines_;
    const auto fits = [&](const QString& s) {
        return fm.boundingRect(QRect(0, 0, width, 100000), Qt::TextWordWrap, s).height() <= maxHeight;
    };
    QString shown = QString(message_).replace(QLatin1Char('\n'), QLatin1Char(' ')).simplified();
    elided_ = !fits(shown);
    if (elided_) {
        // The longest prefix (at a word boundary) that fits with the ellipsis: a binary search on
        // the length, then back to the last space.
        int lo = 0, hi = int(shown.size());
        while (lo < hi) {
            const int mid = (lo + hi + 1) / 2;
            if (fits(shown.left(mid) + QStringLiteral("…")))
                lo = mid;
            else
                hi = mid - 1;
        }
        const int space = int(shown.left(lo).lastIndexOf(QLatin1Char(' ')));
        shown = shown.left(space > lo / 2 ? space : lo) + QStringLiteral("…");
    }
    QLabel::setText(shown);
    setToolTip(elided_ || message_.contains(QLatin1Char('\n')) ? message_ : QString());
}

} // namespace delta::ui
