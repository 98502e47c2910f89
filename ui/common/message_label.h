// MessageLabel: a message (a refusal, a job's summary) in a fixed area: word-wrapped over at most
// `lines` lines at whatever width the layout gives it, the rest elided ("…") with the whole text
// in the tool tip. Neither the text's length nor its lines change the label's size hints, so a
// long message never resizes its panel or the window.
#pragma once

#include <QLabel>

namespace delta::ui {

class MessageLabel : public QLabel {
    Q_OBJECT
public:
    explicit MessageLabel(int lines, QWidget* parent = nullptr);

    void setMessage(const QString& text);
    QString message() const { return message_; }
    // True when what is shown is shorter than the message.
    bool isElided() const { return elided_; }

    QSize sizeHint() const override;
    QSize minimumSizeHint() const override;

protected:
    void resizeEvent(QResizeEvent* event) override;
    void changeEvent(QEvent* event) override;

private:
    void refit();

    int lines_;
    QString message_;
    bool elided_ = false;
};

} // namespace delta::ui
