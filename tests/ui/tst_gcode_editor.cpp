// G-code editor: line-number margin grows with the line count, goToLine, executing-line and error
// marks, highlighting formats.
#include "ui/gcode/gcode_editor.h"
#include "ui/gcode/gcode_highlighter.h"

#include <QTest>
#include <QTextBlock>
#include <QTextLayout>

using namespace delta::ui;

class TstGcodeEditor : public QObject {
    Q_OBJECT

private slots:
    void marginGrowsWithLineCount() {
        GcodeEditor e;
        e.setPlainText(QStringLiteral("G1 X1\n").repeated(9));
        const int small = e.lineNumberAreaWidth();
        e.setPlainText(QStringLiteral("G1 X1\n").repeated(12000));
        QVERIFY(e.lineNumberAreaWidth() > small);
    }

    void goToLineMovesTheCursor() {
        GcodeEditor e;
        e.setPlainText(QStringLiteral("G21\nG90\nG1 X10 Y5\nG1 X0\n"));
        e.goToLine(3, 3);
        QCOMPARE(e.textCursor().blockNumber(), 2);
        QCOMPARE(e.textCursor().positionInBlock(), 3);
        e.goToLine(99); // beyond the end: nothing happens
        QCOMPARE(e.textCursor().blockNumber(), 2);
    }

    void executingAndErrorLinesAreMarked() {
        GcodeEditor e;
        e.setPlainText(QStringLiteral("G21\nG90\nG1 X10 Y5\nG1 X0\n"));
        e.setExecutingLine(2);
        QCOMPARE(e.executingLine(), 2);
        e.setErrorLines({4});
        const auto sel = e.extraSelections();
        QCOMPARE(sel.size(), 2);
        bool sawError = false, sawRunning = false;
        for (const auto& s : sel) {
            if (s.cursor.blockNumber() == 3 && s.format.underlineStyle() == QTextCharFormat::WaveUnderline)
                sawError = true;
            if (s.cursor.blockNumber() == 1)
                sawRunning = true;
        }
        QVERIFY(sawError);
        QVERIFY(sawRunning);
        e.setExecutingLine(0);
        QCOMPARE(e.extraSelections().size(), 1);
    }

    void highlighterColoursWordsAndComments() {
        QTextDocument doc;
        GcodeHighlighter h(&doc);
        doc.setPlainText(QStringLiteral("G1 X10.5 Y-2 F600 ; pen down\nM280 P0 S40 (grip)"));
        h.rehighlight();
        const QTextBlock first = doc.firstBlock();
        const auto formats = first.layout()->formats();
        QVERIFY(!formats.isEmpty());
        QColor gColor, commentColor;
        bool commentItalic = false;
        for (const auto& r : formats) {
            if (r.start == 0)
                gColor = r.format.foreground().color();
            if (r.start == first.text().indexOf(QLatin1Char(';'))) {
                commentColor = r.format.foreground().color();
                commentItalic = r.format.fontItalic();
            }
        }
        QVERIFY(gColor.isValid());
        QVERIFY(commentItalic);
        QVERIFY(gColor != commentColor);
        const auto second = first.next().layout()->formats();
        bool parenComment = false;
        for (const auto& r : second)
            if (r.start == first.next().text().indexOf(QLatin1Char('(')) && r.format.fontItalic())
                parenComment = true;
        QVERIFY(parenComment);
    }
};

QTEST_MAIN(TstGcodeEditor)
#include "tst_gcode_editor.moc"
