// The connected robot's geometry from its firmware's report (robot_geometry.h).
#include "device/robot_geometry.h"

#include "core/base/number_format.h"
#include "device/dialect.h"

namespace delta::device {

namespace {
QString num(double v) {
    return QString::fromStdString(formatNumber(v, 1));
}
} // namespace

QString RobotGeometry::summary() const {
    if (!reported)
        return why;
    const MarlinDelta& d = *reported;
    QString towers;
    const double base[3] = {210, 330, 90};
    for (int i = 0; i < 3; ++i)
        towers +=
            (i ? QStringLiteral(", ") : QString()) + num(base[i] + d.angleTrimDeg[size_t(i)]) + QStringLiteral("°");
    return QStringLiteral(
               "Marlin delta: rods %1 mm, radius %2 mm, height %3 mm, towers at %4, printable radius %5 mm%6")
        .arg(num(d.rodMm), num(d.radiusMm), num(d.heightMm), towers, num(printableRadiusMm),
             printableRadiusAssumed ? QStringLiteral(" (assumed: Marlin does not report it)") : QString());
}

RobotGeometry robotGeometryFromReport(const QString& firmwareName, const QStringList& m503Lines,
                                      const MarlinAssumptions& assumptions) {
    RobotGeometry g;
    g.printableRadiusAssumed = !assumptions.printableRadiusMm;
    if (Dialect::fromFirmwareName(firmwareName).kind() == DialectKind::DeltaStudio) {
        g.why = QStringLiteral("the DeltaStudio firmware reports no geometry of its own (its M665 C0..C2 is what the "
                               "host sent it from a profile): use a profile file");
        return g;
    }
    std::vector<std::string> lines;
    lines.reserve(size_t(m503Lines.size()));
    for (const QString& l : m503Lines)
        lines.push_back(l.toStdString());
    const MarlinProfileRead r = profileFromMarlin(lines, assumptions, "M503");
    if (!r.profile) {
        QStringList why;
        for (const Error& e : r.errors)
            why << QString::fromStdString(e.toString());
        g.why = QStringLiteral("the firmware's geometry could not be read:\n") + why.join(QLatin1Char('\n'));
        return g;
    }
    g.profile = r.profile;
    g.reported = r.delta;
    g.printableRadiusMm = marlinPrintableRadiusMm(*r.delta, assumptions);
    return g;
}

bool geometryDiffers(const RobotProfile& a, const RobotProfile& b) {
    return !(a.columns == b.columns && a.minZMm == b.minZMm && a.singularityMarginRad == b.singularityMarginRad &&
             a.wrist == b.wrist);
}

} // namespace delta::device
