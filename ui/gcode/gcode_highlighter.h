// GcodeHighlighter: colours G-code words (commands, axes, feeds, parameters, comments, line
// numbers) for display only.
#pragma once

#include <QRegularExpression>
#include <QSyntaxHighlighter>
#include <QTextCharFormat>

namespace delta::ui {

class GcodeHighlighter : public QSyntaxHighlighter {
    Q_OBJECT
public:
    explicit GcodeHighlighter(QTextDocument* document);

protected:
    void highlightBlock(const QString& text) override;

private:
    QRegularExpression word_;
    QTextCharFormat motion_, machine_, axis_, feed_, param_, lineNumber_, comment_;
};

} // namespace delta::ui
