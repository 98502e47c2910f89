// GcodeEditor: a plain-text G-code editor with line numbers, error marks and the executing line
// highlighted.
#pragma once

#include <QPlainTextEdit>
#include <QSet>

namespace delta::ui {

class GcodeEditor : public QPlainTextEdit {
    Q_OBJECT
public:
    explicit GcodeEditor(QWidget* parent = nullptr);

    // 1-based line now running on the robot; 0 clears the mark.
    void setExecutingLine(int line);
    int executingLine() const { return executingLine_; }
    // 1-based lines with validation errors (marked in the margin and underlined).
    void setErrorLines(const QSet<int>& lines);
    // Moves the cursor to the start of a 1-based line and shows it.
    void goToLine(int line, int column = 0);

    int lineNumberAreaWidth() const;
    void paintLineNumberArea(QPaintEvent* event);

protected:
    void resizeEvent(QResizeEvent* event) override;

private:
    void updateLineNumberAreaWidth();
    void updateLineNumberArea(const QRect& rect, int dy);
    void refreshSelections();

    QWidget* lineNumberArea_ = nullptr;
    int executingLine_ = 0;
    QSet<int> errorLines_;
};

} // namespace delta::ui
