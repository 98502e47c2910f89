// Physics sanity of the simulated robot's plant (core/plant): motor speed, friction, gravity, switches, encoder, link
// constraint, parameters.
#include "core/plant/plant.h"

#include <QtTest>

#include <cmath>
#include <fstream>
#include <sstream>

using delta::plant::Params;
using delta::plant::Plant;

namespace {

constexpr double kTwoPi = 6.283185307179586;

double pulleyRadiusM(const delta::plant::ColumnParams& c) {
    return c.motorPulleyCircumferenceMm / kTwoPi * 1e-3;
}

// Steady output-shaft speed at a constant average voltage, from the motor equations with the
// runner moving down (gravity helps, kinetic friction opposes): the reference the plant must meet.
double steadyOmega(const Params& p, int col, double volts) {
    const auto& c = p.column[col];
    const double r = pulleyRadiusM(c);
    const double gravity = c.movingMassKg * p.gravityMPerS2 * r;
    const double kinetic = c.gearCoulombNm + c.runnerCoulombN * r;
    const double viscous = c.gearViscousNmsPerRad + c.runnerViscousNsPerMm * r * 1e3 * r;
    const double kR = c.torqueConstantNmPerA / c.armatureResistanceOhm;
    return (kR * volts + gravity - kinetic) / (kR * c.backEmfVsPerRad + viscous);
}

// Smallest duty (of 255) that starts the runner from rest, going down or up.
int breakawayDuty(const Params& p, int col, int sign) {
    for (int d = 1; d <= 255; ++d) {
        Plant plant(p);
        plant.setDriversEnabled(true);
        plant.setDuty(col, sign * d / 255.0);
        plant.advance(0.3);
        if (std::fabs(plant.dropMm(col) - p.column[col].initialDropMm) > 0.01)
            return d;
    }
    return 256;
}

Params frictionless() {
    Params p = Params::thesisPrototype();
    for (auto& c : p.column) {
        c.gearCoulombNm = c.gearStaticNm = 0;
        c.runnerCoulombN = c.runnerStaticN = 0;
        c.gearViscousNmsPerRad = c.runnerViscousNsPerMm = 0;
    }
    return p;
}

} // namespace

class TstPlant : public QObject {
    Q_OBJECT

private slots:
    void fullDutySpeedMatchesMotorEquations_data();
    void fullDutySpeedMatchesMotorEquations();
    void motorIsOfThe20RpmClass();
    void smallDutiesStallMoreOnAAndC();
    void gravityPullsACoastingRunnerDown();
    void frictionHoldsARunnerAgainstGravity();
    void switchOpensAtTheTopWithHysteresis();
    void runnerStopsAtTheTopHardStop();
    void brokenWireReadsOpen();
    void encoderGives10000CountsPer163Mm();
    void encoderIsQuantised();
    void encoderSignAndDeadFault();
    void forwardKinematicsOfRunnersGivesEffector();
    void linkConstraintStopsALoneRunner();
    void disconnectedMotorAndJammedRunnerDoNotMove();
    void servoSlewsToItsPulse();
    void integrationIsDeterministic();
    void resourceFileEqualsDefaults();
    void formatRoundTrips();
    void badParameterFilesAreRefusedPrecisely_data();
    void badParameterFilesAreRefusedPrecisely();
    void perturbationIsSeededAndBounded();
    void geometryFileTakesOnlyGeometry();
};

void TstPlant::fullDutySpeedMatchesMotorEquations_data() {
    QTest::addColumn<int>("col");
    QTest::newRow("A") << 0;
    QTest::newRow("B") << 1;
    QTest::newRow("C") << 2;
}

void TstPlant::fullDutySpeedMatchesMotorEquations() {
    QFETCH(int, col);
    const Params p = Params::thesisPrototype();
    Plant plant(p);
    plant.setDriversEnabled(true);
    plant.setDuty(col, 1.0);
    plant.advance(1.0); // many mechanical time constants (J R / (Kt Ke) ≈ 42 ms)
    const double expected =
        steadyOmega(p, col, p.supplyVoltageV - p.driverDropV) * p.column[col].motorPulleyCircumferenceMm / kTwoPi;
    QVERIFY2(std::fabs(plant.speedMmPerS(col) - expected) < 1e-3 * expected,
             qPrintable(QString("speed %1 mm/s, motor equations give %2").arg(plant.speedMmPerS(col)).arg(expected)));
    // The steady current is the torque balance's.
    QVERIFY(plant.currentA(col) > 0.1 && plant.currentA(col) < 1.0);
    qInfo("column %c at full duty: %.2f mm/s (%.1f rpm), %.3f A", 'A' + col, plant.speedMmPerS(col),
          plant.speedMmPerS(col) / p.column[col].motorPulleyCircumferenceMm * 60.0, plant.currentA(col));
}

void TstPlant::motorIsOfThe20RpmClass() {
    // 12 V straight on the motor (no driver drop), no runner: the no-load speed of a 20 rpm motor
    // (the motor's own brushes and gearbox friction stay).
    Params p = Params::thesisPrototype();
    p.driverDropV = 0;
    for (auto& c : p.column) {
        c.runnerCoulombN = c.runnerStaticN = c.runnerViscousNsPerMm = 0;
        c.movingMassKg = 0;
    }
    Plant plant(p);
    plant.setDriversEnabled(true);
    plant.setDuty(1, 1.0);
    plant.advance(1.0);
    const double rpm = plant.speedMmPerS(1) / p.column[1].motorPulleyCircumferenceMm * 60.0;
    QVERIFY2(rpm > 19.0 && rpm < 21.0, qPrintable(QString("no-load %1 rpm at 12 V").arg(rpm)));
}

void TstPlant::smallDutiesStallMoreOnAAndC() {
    const Params p = Params::thesisPrototype();
    int down[3], up[3];
    for (int col = 0; col < 3; ++col) {
        down[col] = breakawayDuty(p, col, +1);
        up[col] = breakawayDuty(p, col, -1);
        // Analytic break-away: Kt/R · duty · (supply − drop) must exceed the static friction, with
        // gravity helping downwards and hindering upwards.
        const auto& c = p.column[col];
        const double r = pulleyRadiusM(c);
        const double staticNm = c.gearStaticNm + c.runnerStaticN * r;
        const double gravityNm = c.movingMassKg * p.gravityMPerS2 * r;
        const double nmPerDuty =
            c.torqueConstantNmPerA / c.armatureResistanceOhm * (p.supplyVoltageV - p.driverDropV) / 255.0;
        QCOMPARE(down[col], static_cast<int>(std::floor((staticNm - gravityNm) / nmPerDuty)) + 1);
        QCOMPARE(up[col], static_cast<int>(std::floor((staticNm + gravityNm) / nmPerDuty)) + 1);
        QVERIFY(up[col] > down[col]); // gravity
        qInfo("column %c starts at duty %d down, %d up (of 255)", 'A' + col, down[col], up[col]);
    }
    QVERIFY(down[0] > 1.5 * down[1]);
    QVERIFY(down[2] > 1.5 * down[1]);
    QVERIFY(down[1] > 20); // even the smooth column needs a real duty to start
    QCOMPARE(down[0], down[2]);
}

void TstPlant::gravityPullsACoastingRunnerDown() {
    const Params p = frictionless();
    Plant plant(p); // drivers disabled: the bridge is open, the runner coasts
    const double t = 0.2;
    plant.advance(t);
    const auto& c = p.column[0];
    const double r = pulleyRadiusM(c);
    const double inertia = c.inertiaKgM2 + c.movingMassKg * r * r;
    const double accelMmPerS2 = c.movingMassKg * p.gravityMPerS2 * r / inertia * r * 1e3;
    const double expected = 0.5 * accelMmPerS2 * t * t;
    const double fell = plant.dropMm(0) - c.initialDropMm;
    QVERIFY2(std::fabs(fell - expected) < 0.01 * expected + 1e-6,
             qPrintable(QString("fell %1 mm, expected %2").arg(fell).arg(expected)));
    QVERIFY(fell > 0);
}

void TstPlant::frictionHoldsARunnerAgainstGravity() {
    Plant plant(Params::thesisPrototype());
    plant.advance(1.0);
    for (int col = 0; col < 3; ++col)
        QCOMPARE(plant.dropMm(col), plant.params().column[col].initialDropMm);
}

void TstPlant::switchOpensAtTheTopWithHysteresis() {
    const Params p = Params::thesisPrototype();
    Plant plant(p);
    const double start[3] = {1.0, 1.0, 1.0};
    plant.placeRunners(start, true);
    QVERIFY(!plant.switchOpen(1));
    plant.setDriversEnabled(true);
    plant.setDuty(1, -1.0);
    while (!plant.switchOpen(1) && plant.timeS() < 2.0)
        plant.step();
    QVERIFY(plant.switchOpen(1));
    QVERIFY(plant.dropMm(1) <= p.column[1].switchTripDropMm);
    QVERIFY(plant.dropMm(1) > p.column[1].switchTripDropMm - 0.01); // trips on the way, at its point
    double drop[3] = {0.1, 0.1, 0.1};
    plant.placeRunners(drop, false); // within the hysteresis: stays open
    QVERIFY(plant.switchOpen(1));
    drop[1] = p.column[1].switchTripDropMm + p.column[1].switchHysteresisMm + 0.05;
    plant.placeRunners(drop, false);
    plant.step();
    QVERIFY(!plant.switchOpen(1));
}

void TstPlant::runnerStopsAtTheTopHardStop() {
    const Params p = Params::thesisPrototype();
    Plant plant(p);
    plant.setDriversEnabled(true);
    plant.setDuty(1, -1.0);
    plant.advance(10.0);
    QCOMPARE(plant.dropMm(1), p.column[1].topStopDropMm);
    QCOMPARE(plant.speedMmPerS(1), 0.0);
    QVERIFY(plant.hardStopSteps(1) > 0);
    // Stalled against the stop: the current is the stall current V/R.
    const double stall = (p.supplyVoltageV - p.driverDropV) / p.column[1].armatureResistanceOhm;
    QVERIFY(std::fabs(plant.currentA(1) + stall) < 1e-6);
    QVERIFY(plant.switchOpen(1));
}

void TstPlant::brokenWireReadsOpen() {
    Plant plant(Params::thesisPrototype());
    QVERIFY(!plant.switchOpen(2));
    plant.faults().switchWireBroken[2] = true;
    QVERIFY(plant.switchOpen(2));
    QVERIFY(!plant.switchPressed(2));
    QVERIFY(!plant.switchOpen(0));
    plant.faults().switchWireBroken[2] = false;
    QVERIFY(!plant.switchOpen(2));
}

void TstPlant::encoderGives10000CountsPer163Mm() {
    Plant plant(Params::thesisPrototype());
    QVERIFY(std::fabs(plant.countsPerMm(0) - 10000.0 / 163.0) < 1e-9);
    double drop[3] = {0, 0, 0};
    plant.placeRunners(drop, true);
    drop[0] = drop[1] = drop[2] = 163.0 + 1e-6;
    plant.placeRunners(drop, false);
    for (int col = 0; col < 3; ++col)
        QCOMPARE(plant.encoderCount(col), 10000);
}

void TstPlant::encoderIsQuantised() {
    Plant plant(Params::thesisPrototype());
    double drop[3] = {10, 10, 10};
    plant.placeRunners(drop, true);
    const double countMm = 163.0 / 10000.0;
    int changes = 0, previous = plant.encoderCount(0);
    for (int k = 1; k <= 100; ++k) {
        drop[0] = 10 + k * countMm / 10.0; // ten steps per count
        plant.placeRunners(drop, false);
        const int now = plant.encoderCount(0);
        QVERIFY(now == previous || now == previous + 1);
        changes += now != previous;
        previous = now;
    }
    QVERIFY(changes == 10 || changes == 9);
    QCOMPARE(plant.encoderCount(0), static_cast<int>(std::floor((10 + 10 * countMm) * plant.countsPerMm(0))) -
                                        static_cast<int>(std::floor(10 * plant.countsPerMm(0))));
}

void TstPlant::encoderSignAndDeadFault() {
    Params p = Params::thesisPrototype();
    p.column[1].encoderSign = -1;
    Plant plant(p);
    plant.setDriversEnabled(true);
    for (int col = 0; col < 3; ++col)
        plant.setDuty(col, 1.0);
    plant.advance(0.5);
    QVERIFY(plant.encoderCount(0) > 100);
    QVERIFY(plant.encoderCount(1) < -100);
    plant.faults().encoderDead[2] = true;
    const int frozen = plant.encoderCount(2);
    plant.advance(0.5);
    QCOMPARE(plant.encoderCount(2), frozen);
    QVERIFY(plant.dropMm(2) > p.column[2].initialDropMm + 5.0);
}

void TstPlant::forwardKinematicsOfRunnersGivesEffector() {
    const Params p = Params::thesisPrototype();
    Plant plant(p);
    const double targets[][3] = {{0, 0, 100}, {30, -20, 60}, {-40, 25, 150}};
    for (const auto& t : targets) {
        double drop[3] = {0, 0, 0};
        QVERIFY(delta::portable::inverse(p.geometry, t[0], t[1], t[2], drop));
        plant.placeRunners(drop, false);
        QVERIFY(plant.effectorValid());
        const auto e = plant.effectorMm();
        QVERIFY(std::fabs(e.x - t[0]) < 1e-9 && std::fabs(e.y - t[1]) < 1e-9 && std::fabs(e.z - t[2]) < 1e-9);
    }
    // The thesis §7.1 point (0, 0, 100): column A's drop is 245.64 mm (eq. 5.8).
    double drop[3] = {0, 0, 0};
    QVERIFY(delta::portable::inverse(p.geometry, 0.0, 0.0, 100.0, drop));
    QVERIFY(std::fabs(drop[0] - (520.0 - std::sqrt(230.0 * 230.0 - 150.0 * 150.0) - 100.0)) < 1e-9);
}

void TstPlant::linkConstraintStopsALoneRunner() {
    const Params p = Params::thesisPrototype();
    Plant plant(p);
    plant.setDriversEnabled(true);
    plant.setDuty(1, 1.0); // B goes down alone; A and C are held by their friction
    plant.advance(60.0);
    QVERIFY(plant.constraintSteps(1) > 0);
    QVERIFY(plant.dropMm(1) < p.column[1].bottomStopDropMm);
    QCOMPARE(plant.speedMmPerS(1), 0.0);
    QVERIFY(plant.effectorValid());
    QCOMPARE(plant.dropMm(0), p.column[0].initialDropMm);
    // The links are pulled straight: B's link is at full stretch, no further drop has a solution.
    double drop[3] = {plant.dropMm(0), plant.dropMm(1) + 0.01, plant.dropMm(2)};
    delta::plant::Vec3 e;
    QVERIFY(!plant.forward(drop, e) || e.z < p.bedContactZMm);
}

void TstPlant::disconnectedMotorAndJammedRunnerDoNotMove() {
    const Params p = Params::thesisPrototype();
    Plant plant(p);
    plant.faults().motorDisconnected[0] = true;
    plant.faults().runnerJammed[2] = true;
    plant.setDriversEnabled(true);
    for (int col = 0; col < 3; ++col)
        plant.setDuty(col, 0.5);
    plant.advance(1.0);
    QCOMPARE(plant.dropMm(0), p.column[0].initialDropMm);
    QCOMPARE(plant.currentA(0), 0.0);
    QVERIFY(plant.dropMm(1) > p.column[1].initialDropMm + 1.0);
    QCOMPARE(plant.dropMm(2), p.column[2].initialDropMm);
    QVERIFY(plant.currentA(2) > 0.3); // stalled: the current rises to V/R
}

void TstPlant::servoSlewsToItsPulse() {
    const Params p = Params::thesisPrototype();
    Plant plant(p);
    QCOMPARE(plant.servoAngleDeg(), 90.0);
    plant.setServoPulseUs(p.servo.minPulseUs); // 0°
    plant.advance(0.1);
    QVERIFY(std::fabs(plant.servoAngleDeg() - (90.0 - 60.0)) < 0.1);
    plant.advance(0.1);
    QCOMPARE(plant.servoAngleDeg(), 0.0);
    plant.setServoPulseUs(0.5 * (p.servo.minPulseUs + p.servo.maxPulseUs));
    plant.advance(0.5);
    QVERIFY(std::fabs(plant.servoAngleDeg() - 90.0) < 1e-9);
    plant.setServoPulseUs(0); // no pulses: holds
    plant.advance(0.5);
    QVERIFY(std::fabs(plant.servoAngleDeg() - 90.0) < 1e-9);
}

void TstPlant::integrationIsDeterministic() {
    auto run = []() {
        Plant plant(Params::thesisPrototype());
        plant.setDriversEnabled(true);
        for (int k = 0; k < 3000; ++k) {
            for (int col = 0; col < 3; ++col)
                plant.setDuty(col, std::sin(k * 0.01 + col) * 0.8);
            for (int s = 0; s < 10; ++s)
                plant.step();
        }
        return std::vector<double>{plant.dropMm(0),   plant.dropMm(1),      plant.dropMm(2),
                                   plant.currentA(0), plant.speedMmPerS(2), static_cast<double>(plant.encoderCount(1))};
    };
    QCOMPARE(run(), run());
}

void TstPlant::resourceFileEqualsDefaults() {
    Params fromFile = Params::thesisPrototype();
    fromFile.supplyVoltageV = 99; // must be overwritten by the file
    const auto err = delta::plant::loadParams(DELTA_PLANT_RESOURCE_DIR "/thesis-prototype.plant", fromFile);
    QVERIFY2(!err, err ? err->toString().c_str() : "");
    QCOMPARE(QString::fromStdString(delta::plant::formatParams(fromFile)),
             QString::fromStdString(delta::plant::formatParams(Params::thesisPrototype())));
}

void TstPlant::formatRoundTrips() {
    Params p = Params::thesisPrototype();
    p.column[2].runnerCoulombN = 12.345678901234567;
    p.geometry.column[1].linkMm = 231.5;
    p.column[0].encoderSign = -1;
    Params back;
    QVERIFY(!delta::plant::parseParams(delta::plant::formatParams(p), "mem", back));
    QCOMPARE(QString::fromStdString(delta::plant::formatParams(back)),
             QString::fromStdString(delta::plant::formatParams(p)));
    QCOMPARE(back.column[2].runnerCoulombN, 12.345678901234567);
}

void TstPlant::badParameterFilesAreRefusedPrecisely_data() {
    QTest::addColumn<QString>("text");
    QTest::addColumn<QString>("message");
    QTest::newRow("unknown key") << "supplyVoltageV = 12\nA.runnerFriction = 3\n"
                                 << "f.plant:2: A.runnerFriction: unknown key";
    QTest::newRow("not a number") << "# c\n\nB.runnerCoulombN = 1O\n"
                                  << "f.plant:3: B.runnerCoulombN: '1O' is not a finite number";
    QTest::newRow("no equals") << "driverDropV 2\n"
                               << "f.plant:1: expected key = value, got 'driverDropV 2'";
    QTest::newRow("missing value") << "driverDropV =\n"
                                   << "f.plant:1: driverDropV: missing value";
    QTest::newRow("twice") << "driverDropV = 1\ndriverDropV = 2\n"
                           << "f.plant:2: driverDropV: given twice (first on line 1)";
    QTest::newRow("not an integer") << "C.encoderCountsPerRev = 1200.5\n"
                                    << "f.plant:1: C.encoderCountsPerRev: '1200.5' is not an integer";
    QTest::newRow("static below kinetic")
        << "A.runnerCoulombN = 90\n"
        << "f.plant:1: A.runnerStaticN: break-away friction must be at least the kinetic runnerCoulombN";
    QTest::newRow("negative resistance") << "\nB.armatureResistanceOhm = -1\n"
                                         << "f.plant:2: B.armatureResistanceOhm: must be positive";
    QTest::newRow("sub-step") << "subStepS = 0.01\n"
                              << "f.plant:1: subStepS: must lie in [1e-6, 1e-3] s (the control tick is 1 ms)";
    QTest::newRow("sign") << "A.motorSign = 0\n"
                          << "f.plant:1: A.motorSign: must be 1 or -1";
}

void TstPlant::badParameterFilesAreRefusedPrecisely() {
    QFETCH(QString, text);
    QFETCH(QString, message);
    Params p = Params::thesisPrototype();
    const std::string before = delta::plant::formatParams(p);
    const auto err = delta::plant::parseParams(text.toStdString(), "f.plant", p);
    QVERIFY(err.has_value());
    QCOMPARE(QString::fromStdString(err->toString()), message);
    QCOMPARE(delta::plant::formatParams(p), before); // nothing changed
}

void TstPlant::perturbationIsSeededAndBounded() {
    Params a = Params::thesisPrototype(), b = a, c = a;
    delta::plant::perturbGeometry(a, 7, 1.5);
    delta::plant::perturbGeometry(b, 7, 1.5);
    delta::plant::perturbGeometry(c, 8, 1.5);
    QCOMPARE(delta::plant::formatParams(a), delta::plant::formatParams(b));
    QVERIFY(delta::plant::formatParams(a) != delta::plant::formatParams(c));
    const Params nominal = Params::thesisPrototype();
    double largest = 0;
    for (int col = 0; col < 3; ++col) {
        const auto& g = a.geometry.column[col];
        const auto& n = nominal.geometry.column[col];
        for (double d : {g.axisX - n.axisX, g.axisY - n.axisY, g.heightMm - n.heightMm, g.linkMm - n.linkMm}) {
            QVERIFY(std::fabs(d) <= 1.5);
            largest = std::max(largest, std::fabs(d));
        }
    }
    QVERIFY(largest > 0.1);
    QVERIFY(!delta::plant::validate(a, "perturbed"));
}

void TstPlant::geometryFileTakesOnlyGeometry() {
    Params p = Params::thesisPrototype();
    QVERIFY(!delta::plant::parseParams("A.axisXMm = 0.7\nC.linkMm = 229.2\nB.effectorOffsetYMm = 1\n", "g", p, true));
    QCOMPARE(p.geometry.column[0].axisX, 0.7);
    QCOMPARE(p.geometry.column[2].linkMm, 229.2);
    const std::string before = delta::plant::formatParams(p);
    const auto err = delta::plant::parseParams("A.heightMm = 521\nA.runnerCoulombN = 3\n", "g", p, true);
    QVERIFY(err.has_value());
    QCOMPARE(
        QString::fromStdString(err->toString()),
        QString(
            "g:2: A.runnerCoulombN: not a geometry key (a geometry file sets axes, heights, links, effector offsets)"));
    QCOMPARE(delta::plant::formatParams(p), before);
}

QTEST_GUILESS_MAIN(TstPlant)
#include "tst_plant.moc"
