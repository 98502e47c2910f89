// ConsolePanel: shows the session's console lines; commands typed here go through RobotSession.
#include "ui/console/console_panel.h"

#include "device/robot_session.h"

#include <QCheckBox>
#include <QFontDatabase>
#include <QHBoxLayout>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QScrollBar>
#include <QVBoxLayout>

namespace delta::ui {

ConsolePanel::ConsolePanel(device::RobotSession* session, QWidget* parent)
    : QWidget(parent), session_(session), view_(new QPlainTextEdit(this)), filter_(new QLineEdit(this)),
      hideReports_(new QCheckBox(tr("Hide ok and routine reports"), this)), entry_(new QLineEdit(this)),
      send_(new QPushButton(tr("Send"), this)) {
    setObjectName(QStringLiteral("consolePanel"));
    view_->setReadOnly(true);
    view_->setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
    view_->setMaximumBlockCount(kMaxLines);
    view_->setObjectName(QStringLiteral("consoleView"));
    view_->setMinimumHeight(48);
    filter_->setPlaceholderText(tr("Filter (text contained in the line)"));
    filter_->setClearButtonEnabled(true);
    filter_->setObjectName(QStringLiteral("consoleFilter"));
    entry_->setPlaceholderText(tr("G-code or M-code to send, e.g. M114 (Up/Down: history)"));
    entry_->setObjectName(QStringLiteral("consoleEntry"));
    entry_->installEventFilter(this);
    hideReports_->setChecked(true);
    auto* clearButton = new QPushButton(tr("Clear"), this);

    auto* top = new QHBoxLayout;
    top->addWidget(filter_, 1);
    top->addWidget(hideReports_);
    top->addWidget(clearButton);
    auto* bottom = new QHBoxLayout;
    bottom->addWidget(entry_, 1);
    bottom->addWidget(send_);
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(4, 4, 4, 4);
    layout->addLayout(top);
    layout->addWidget(view_, 1);
    layout->addLayout(bottom);

    connect(filter_, &QLineEdit::textChanged, this, &ConsolePanel::render);
    connect(hideReports_, &QCheckBox::toggled, this, &ConsolePanel::render);
    connect(clearButton, &QPushButton::clicked, this, &ConsolePanel::clear);
    connect(entry_, &QLineEdit::returnPressed, this, &ConsolePanel::sendEntry);
    connect(send_, &QPushButton::clicked, this, &ConsolePanel::sendEntry);
    connect(session_, &device::RobotSession::consoleLine, this,
            [this](bool sent, const QString& text) { appendLine(sent, text); });
    connect(session_, &device::RobotSession::commandFailed, this,
            [this](const QString& command, const QString& reason) {
                appendLine(false, tr("failed: %1: %2").arg(command, reason));
            });
}

bool ConsolePanel::passes(const Line& line) const {
    if (hideReports_->isChecked() && !line.sent && device::isRoutineReport(line.text))
        return false;
    const QString f = filter_->text();
    return f.isEmpty() || line.text.contains(f, Qt::CaseInsensitive);
}

static QString formatLine(bool sent, const QString& text) {
    return (sent ? QStringLiteral("> ") : QStringLiteral("< ")) + text;
}

void ConsolePanel::appendLine(bool sent, const QString& text) {
    lines_.append({sent, text});
    if (lines_.size() > kMaxLines)
        lines_.remove(0, lines_.size() - kMaxLines);
    if (!passes(lines_.back()))
        return;
    QScrollBar* bar = view_->verticalScrollBar();
    const bool atEnd = bar->value() == bar->maximum();
    view_->appendPlainText(formatLine(sent, text));
    if (atEnd)
        bar->setValue(bar->maximum());
}

void ConsolePanel::render() {
    QStringList shown;
    for (const Line& l : std::as_const(lines_))
        if (passes(l))
            shown << formatLine(l.sent, l.text);
    view_->setPlainText(shown.join(QLatin1Char('\n')));
    view_->verticalScrollBar()->setValue(view_->verticalScrollBar()->maximum());
}

QStringList ConsolePanel::visibleLines() const {
    QStringList shown;
    for (const Line& l : lines_)
        if (passes(l))
            shown << formatLine(l.sent, l.text);
    return shown;
}

void ConsolePanel::clear() {
    lines_.clear();
    view_->clear();
}

void ConsolePanel::sendEntry() {
    const QString text = entry_->text().trimmed();
    if (text.isEmpty())
        return;
    if (history_.isEmpty() || history_.back() != text)
        history_ << text;
    historyPos_ = int(history_.size());
    const device::Result r = session_->sendRaw(text);
    if (!r)
        appendLine(false, tr("refused: %1").arg(r.message()));
    entry_->clear();
}

bool ConsolePanel::eventFilter(QObject* watched, QEvent* event) {
    if (watched == entry_ && event->type() == QEvent::KeyPress) {
        auto* key = static_cast<QKeyEvent*>(event);
        if (key->key() == Qt::Key_Up && !history_.isEmpty()) {
            historyPos_ = qMax(0, historyPos_ - 1);
            entry_->setText(history_[historyPos_]);
            return true;
        }
        if (key->key() == Qt::Key_Down && !history_.isEmpty()) {
            historyPos_ = qMin(int(history_.size()), historyPos_ + 1);
            entry_->setText(historyPos_ < history_.size() ? history_[historyPos_] : QString());
            return true;
        }
    }
    return QWidget::eventFilter(watched, event);
}

} // namespace delta::ui
