// The e2e tests' job: distinct reachable moves round a circle 80 mm below the home position, after a G28.
#pragma once

#include "core/profile/robot_profile.h"
#include "core/program/program_validation.h"

#include <QStringList>

#include <cmath>

// `moves` moves once round the circle (short moves: the simulated time the planner needs stays small).
inline QStringList circleJob(int moves) {
    const Eigen::Vector3d home = delta::homePositionMm(delta::RobotProfile::thesisPrototype());
    QStringList lines{QStringLiteral("G28"), QStringLiteral("G1 X30 Y0 Z%1 F3000").arg(home.z() - 80, 0, 'f', 3)};
    for (int i = 1; i < moves; ++i) {
        const double a = 2 * M_PI * i / moves;
        lines << QStringLiteral("G1 X%1 Y%2 F6000").arg(30 * std::cos(a), 0, 'f', 3).arg(30 * std::sin(a), 0, 'f', 3);
    }
    return lines;
}
