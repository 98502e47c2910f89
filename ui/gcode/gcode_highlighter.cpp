// GcodeHighlighter: a display-only colouring of G-code; the parser in core/program decides what a
// line means.
#include "ui/gcode/gcode_highlighter.h"

namespace delta::ui {

GcodeHighlighter::GcodeHighlighter(QTextDocument* document)
    : QSyntaxHighlighter(document), word_(QStringLiteral("([A-Za-z])\\s*([-+]?[0-9]*\\.?[0-9]+)")) {
    motion_.setForeground(QColor(0x1f, 0x4e, 0xa8));
    motion_.setFontWeight(QFont::Bold);
    machine_.setForeground(QColor(0x8a, 0x2b, 0xb0));
    machine_.setFontWeight(QFont::Bold);
    axis_.setForeground(QColor(0x10, 0x70, 0x40));
    feed_.setForeground(QColor(0xa0, 0x60, 0x00));
    param_.setForeground(QColor(0x60, 0x60, 0x60));
    lineNumber_.setForeground(QColor(0x90, 0x90, 0x90));
    comment_.setForeground(QColor(0x70, 0x80, 0x70));
    comment_.setFontItalic(true);
}

void GcodeHighlighter::highlightBlock(const QString& text) {
    // A comment runs from ';' to the end of the line, or sits in parentheses.
    qsizetype end = text.indexOf(QLatin1Char(';'));
    if (end < 0)
        end = text.size();
    else
        setFormat(int(end), int(text.size() - end), comment_);
    const QString code = text.left(end);
    for (qsizetype open = code.indexOf(QLatin1Char('(')); open >= 0; open = code.indexOf(QLatin1Char('('), open + 1)) {
        qsizetype close = code.indexOf(QLatin1Char(')'), open);
        if (close < 0)
            close = code.size() - 1;
        setFormat(int(open), int(close - open + 1), comment_);
    }
    auto it = word_.globalMatch(code);
    while (it.hasNext()) {
        const auto m = it.next();
        if (format(int(m.capturedStart())) == comment_)
            continue;
        const QChar letter = m.captured(1).at(0).toUpper();
        const QTextCharFormat* f = &param_;
        if (letter == QLatin1Char('G'))
            f = &motion_;
        else if (letter == QLatin1Char('M'))
            f = &machine_;
        else if (letter == QLatin1Char('X') || letter == QLatin1Char('Y') || letter == QLatin1Char('Z'))
            f = &axis_;
        else if (letter == QLatin1Char('F'))
            f = &feed_;
        else if (letter == QLatin1Char('N'))
            f = &lineNumber_;
        setFormat(int(m.capturedStart()), int(m.capturedLength()), *f);
    }
}

} // namespace delta::ui
