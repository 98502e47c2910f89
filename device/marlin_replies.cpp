// Parsers of a stock Marlin 2.x delta's report lines.
#include "device/marlin_replies.h"

#include <QRegularExpression>

namespace delta::device::marlin {

namespace {
bool number(const QString& word, const QString& key, double& out) {
    if (!word.startsWith(key) || word.size() == key.size())
        return false;
    bool ok = false;
    out = word.mid(key.size()).toDouble(&ok);
    return ok;
}
} // namespace

bool parsePosition(const QString& line, RobotPosition& out) {
    if (!line.startsWith(QLatin1String("X:")))
        return false;
    const int count = line.indexOf(QLatin1String(" Count "));
    if (count < 0)
        return false;
    // The counts: "A:35497B:35497C:35497" (glued), or spaced.
    static const QRegularExpression counts(QStringLiteral(R"(^A:(-?\d+)\s*B:(-?\d+)\s*C:(-?\d+)\s*$)"));
    const QRegularExpressionMatch m = counts.match(line.mid(count + 7).trimmed());
    if (!m.hasMatch())
        return false;
    RobotPosition p;
    bool haveX = false, haveY = false, haveZ = false;
    for (const QString& w : line.left(count).split(QLatin1Char(' '), Qt::SkipEmptyParts)) {
        double v = 0;
        if (number(w, QStringLiteral("X:"), v))
            p.xMm = v, haveX = true;
        else if (number(w, QStringLiteral("Y:"), v))
            p.yMm = v, haveY = true;
        else if (number(w, QStringLiteral("Z:"), v))
            p.zMm = v, haveZ = true;
        else if (!number(w, QStringLiteral("E:"), v))
            return false; // a word this report does not have
    }
    if (!haveX || !haveY || !haveZ)
        return false;
    p.cartesianKnown = true;
    p.counts = {qint32(m.captured(1).toLong()), qint32(m.captured(2).toLong()), qint32(m.captured(3).toLong())};
    out = p;
    return true;
}

bool parseSwitchLine(const QString& line, int& column, bool& triggered) {
    static const QRegularExpression re(QStringLiteral(R"(^([xyz])_max: (open|TRIGGERED)$)"));
    const QRegularExpressionMatch m = re.match(line.trimmed());
    if (!m.hasMatch())
        return false;
    column = m.captured(1).at(0).unicode() - 'x';
    triggered = m.captured(2) == QLatin1String("TRIGGERED");
    return true;
}

QString unknownCommand(const QString& line) {
    static const QLatin1String prefix("echo:Unknown command:");
    if (!line.startsWith(prefix))
        return {};
    return line.mid(5).trimmed();
}

bool isHalted(const QString& errorText) {
    return errorText.startsWith(QLatin1String("Printer halted"));
}

} // namespace delta::device::marlin
