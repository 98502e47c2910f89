// Tests of the plant's true geometry as a profile (core/calibration/true_geometry): one mapping, one reader of the
// plant file.
#include "core/calibration/true_geometry.h"

#include <QFile>
#include <QTemporaryDir>
#include <QtTest>

using namespace delta;

class TstTrueGeometry : public QObject {
    Q_OBJECT
private slots:
    void mapsThePlantOntoTheProfile();
    void readsADumpedPlantFile();
    void refusesAFileWithoutTheGeometry();
    void refusesABadValueWithItsLine();
};

namespace {
QString writeText(const QTemporaryDir& dir, const char* name, const std::string& text) {
    const QString path = dir.filePath(name);
    QFile f(path);
    if (f.open(QIODevice::WriteOnly))
        f.write(text.data(), qint64(text.size()));
    return path;
}
} // namespace

void TstTrueGeometry::mapsThePlantOntoTheProfile() {
    const RobotProfile nominal = RobotProfile::thesisPrototype();
    plant::Params p = plant::Params::thesisPrototype();
    plant::perturbGeometry(p, 7, 3.0);
    p.column[1].encoderCountsPerRev = 2400;
    const RobotProfile truth = profileWithTrueGeometry(nominal, p);
    for (int c = 0; c < kColumnCount; ++c) {
        const portable::Column<double>& g = p.geometry.column[c];
        QCOMPARE(truth.columns[c].axisXMm, g.axisX);
        QCOMPARE(truth.columns[c].axisYMm, g.axisY);
        QCOMPARE(truth.columns[c].heightMm, g.heightMm);
        QCOMPARE(truth.columns[c].linkMm, g.linkMm);
        QCOMPARE(truth.columns[c].effectorOffsetXMm, g.effectorOffsetX);
        QCOMPARE(truth.columns[c].effectorOffsetYMm, g.effectorOffsetY);
        QCOMPARE(truth.columns[c].countsPerMm,
                 p.column[c].encoderCountsPerRev / p.column[c].encoderPulleyCircumferenceMm);
        QCOMPARE(truth.columns[c].minDropMm, nominal.columns[c].minDropMm); // not geometry: the nominal's
    }
    QCOMPARE(truth.name, nominal.name);
}

void TstTrueGeometry::readsADumpedPlantFile() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    plant::Params p = plant::Params::thesisPrototype();
    plant::perturbGeometry(p, 3, 2.0);
    const QString path = writeText(dir, "true.plant", plant::formatParams(p));
    const RobotProfile nominal = RobotProfile::thesisPrototype();
    Error error;
    const std::optional<RobotProfile> truth = loadTrueGeometry(path.toStdString(), nominal, &error);
    QVERIFY2(truth, error.toString().c_str());
    const RobotProfile expected = profileWithTrueGeometry(nominal, p);
    for (int c = 0; c < kColumnCount; ++c) {
        QCOMPARE(truth->columns[c].axisXMm, expected.columns[c].axisXMm);
        QCOMPARE(truth->columns[c].axisYMm, expected.columns[c].axisYMm);
        QCOMPARE(truth->columns[c].heightMm, expected.columns[c].heightMm);
        QCOMPARE(truth->columns[c].linkMm, expected.columns[c].linkMm);
        QCOMPARE(truth->columns[c].countsPerMm, expected.columns[c].countsPerMm);
        QVERIFY(truth->columns[c].axisXMm != nominal.columns[c].axisXMm ||
                truth->columns[c].linkMm != nominal.columns[c].linkMm);
    }
}

void TstTrueGeometry::refusesAFileWithoutTheGeometry() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = writeText(dir, "part.plant", "A.axisXMm = 1\nsupplyVoltageV = 12\n");
    Error error;
    QVERIFY(!loadTrueGeometry(path.toStdString(), RobotProfile::thesisPrototype(), &error));
    QCOMPARE(QString::fromStdString(error.toString()),
             path + ": A.axisYMm: missing (a true-geometry file sets every column's axisXMm, axisYMm, heightMm and "
                    "linkMm)");
    QVERIFY(!loadTrueGeometry((path + ".missing").toStdString(), RobotProfile::thesisPrototype(), &error));
    QCOMPARE(QString::fromStdString(error.toString()), path + ".missing: cannot open the file");
}

void TstTrueGeometry::refusesABadValueWithItsLine() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString path = writeText(dir, "bad.plant", "# truth\nA.axisXMm = 1\nB.linkMm = long\n");
    Error error;
    QVERIFY(!loadTrueGeometry(path.toStdString(), RobotProfile::thesisPrototype(), &error));
    QCOMPARE(QString::fromStdString(error.toString()), path + ":3: B.linkMm: 'long' is not a finite number");
    QCOMPARE(error.line, 3);
    QCOMPARE(QString::fromStdString(error.field), QString("B.linkMm"));
}

QTEST_APPLESS_MAIN(TstTrueGeometry)
#include "tst_true_geometry.moc"
