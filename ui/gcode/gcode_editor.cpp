// GcodeEditor: line-number margin, executing-line and error highlights over QPlainTextEdit.
#include "ui/gcode/gcode_editor.h"

#include <QFontDatabase>
#include <QPainter>
#include <QScrollBar>
#include <QTextBlock>

namespace delta::ui {

namespace {
class LineNumberArea : public QWidget {
public:
    explicit LineNumberArea(GcodeEditor* editor) : QWidget(editor), editor_(editor) {}
    QSize sizeHint() const override { return {editor_->lineNumberAreaWidth(), 0}; }

protected:
    void paintEvent(QPaintEvent* event) override { editor_->paintLineNumberArea(event); }

private:
    GcodeEditor* editor_;
};
} // namespace

GcodeEditor::GcodeEditor(QWidget* parent) : QPlainTextEdit(parent), lineNumberArea_(new LineNumberArea(this)) {
    setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
    setLineWrapMode(QPlainTextEdit::NoWrap);
    setTabChangesFocus(false);
    connect(this, &QPlainTextEdit::blockCountChanged, this, &GcodeEditor::updateLineNumberAreaWidth);
    connect(this, &QPlainTextEdit::updateRequest, this, &GcodeEditor::updateLineNumberArea);
    connect(this, &QPlainTextEdit::cursorPositionChanged, this, &GcodeEditor::refreshSelections);
    updateLineNumberAreaWidth();
}

int GcodeEditor::lineNumberAreaWidth() const {
    int digits = 1;
    for (int max = qMax(1, blockCount()); max >= 10; max /= 10)
        ++digits;
    return 10 + fontMetrics().horizontalAdvance(QLatin1Char('9')) * (digits + 1);
}

void GcodeEditor::updateLineNumberAreaWidth() {
    setViewportMargins(lineNumberAreaWidth(), 0, 0, 0);
}

void GcodeEditor::updateLineNumberArea(const QRect& rect, int dy) {
    if (dy != 0)
        lineNumberArea_->scroll(0, dy);
    else
        lineNumberArea_->update(0, rect.y(), lineNumberArea_->width(), rect.height());
    if (rect.contains(viewport()->rect()))
        updateLineNumberAreaWidth();
}

void GcodeEditor::resizeEvent(QResizeEvent* event) {
    QPlainTextEdit::resizeEvent(event);
    const QRect cr = contentsRect();
    lineNumberArea_->setGeometry(QRect(cr.left(), cr.top(), lineNumberAreaWidth(), cr.height()));
}

void GcodeEditor::paintLineNumberArea(QPaintEvent* event) {
    QPainter painter(lineNumberArea_);
    painter.fillRect(event->rect(), palette().color(QPalette::AlternateBase));
    QTextBlock block = firstVisibleBlock();
    int number = block.blockNumber() + 1;
    int top = qRound(blockBoundingGeometry(block).translated(contentOffset()).top());
    int bottom = top + qRound(blockBoundingRect(block).height());
    const int w = lineNumberArea_->width();
    while (block.isValid() && top <= event->rect().bottom()) {
        if (block.isVisible() && bottom >= event->rect().top()) {
            if (errorLines_.contains(number))
                painter.fillRect(0, top, 4, bottom - top, QColor(0xd0, 0x30, 0x30));
            if (number == executingLine_)
                painter.fillRect(0, top, w, bottom - top, QColor(0x9c, 0xd6, 0x8f));
            painter.setPen(errorLines_.contains(number) ? QColor(0xc0, 0x20, 0x20)
                                                        : palette().color(QPalette::PlaceholderText));
            painter.drawText(0, top, w - 4, fontMetrics().height(), Qt::AlignRight, QString::number(number));
        }
        block = block.next();
        top = bottom;
        bottom = top + qRound(blockBoundingRect(block).height());
        ++number;
    }
}

void GcodeEditor::setExecutingLine(int line) {
    if (line == executingLine_)
        return;
    executingLine_ = line;
    refreshSelections();
    if (line > 0) {
        const QTextBlock block = document()->findBlockByNumber(line - 1);
        if (block.isValid()) {
            // Keep the running line in view without moving the user's cursor.
            const QRectF r = blockBoundingGeometry(block).translated(contentOffset());
            if (r.top() < 0 || r.bottom() > viewport()->height()) {
                const int target = qMax(0, line - 1 - viewport()->height() / qMax(1, fontMetrics().height()) / 2);
                verticalScrollBar()->setValue(target);
            }
        }
    }
    lineNumberArea_->update();
}

void GcodeEditor::setErrorLines(const QSet<int>& lines) {
    errorLines_ = lines;
    refreshSelections();
    lineNumberArea_->update();
}

void GcodeEditor::goToLine(int line, int column) {
    const QTextBlock block = document()->findBlockByNumber(line - 1);
    if (!block.isValid())
        return;
    QTextCursor c(block);
    c.movePosition(QTextCursor::Right, QTextCursor::MoveAnchor, qBound(0, column, block.length() - 1));
    setTextCursor(c);
    centerCursor();
    setFocus();
}

void GcodeEditor::refreshSelections() {
    QList<QTextEdit::ExtraSelection> selections;
    for (int line : std::as_const(errorLines_)) {
        const QTextBlock block = document()->findBlockByNumber(line - 1);
        if (!block.isValid())
            continue;
        QTextEdit::ExtraSelection sel;
        sel.format.setUnderlineStyle(QTextCharFormat::WaveUnderline);
        sel.format.setUnderlineColor(QColor(0xd0, 0x30, 0x30));
        sel.format.setBackground(QColor(0xff, 0xe8, 0xe8));
        sel.format.setProperty(QTextFormat::FullWidthSelection, true);
        sel.cursor = QTextCursor(block);
        sel.cursor.movePosition(QTextCursor::EndOfBlock, QTextCursor::KeepAnchor);
        selections.append(sel);
    }
    if (executingLine_ > 0) {
        const QTextBlock block = document()->findBlockByNumber(executingLine_ - 1);
        if (block.isValid()) {
            QTextEdit::ExtraSelection sel;
            sel.format.setBackground(QColor(0xd8, 0xf0, 0xd0));
            sel.format.setProperty(QTextFormat::FullWidthSelection, true);
            sel.cursor = QTextCursor(block);
            selections.append(sel);
        }
    }
    setExtraSelections(selections);
}

} // namespace delta::ui
