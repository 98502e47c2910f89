// A plant's true geometry as a robot profile: what a calibration or an accuracy run on the
// simulated robot compares with (the in-process plant, or a deltasim --dump-params file).
#pragma once

#include "core/plant/plant_params.h"
#include "core/profile/robot_profile.h"

#include <optional>
#include <string>

namespace delta {

// `nominal` with the plant's column axes, heights, link lengths and effector offsets, and its
// encoder ratio (counts per mm = encoderCountsPerRev / encoderPulleyCircumferenceMm, as
// core/plant/plant.cpp quantises).
RobotProfile profileWithTrueGeometry(const RobotProfile& nominal, const plant::Params& plant);

// Reads a plant parameter file (deltasim --dump-params) with plant::loadParams, over the thesis
// prototype's parameters, and returns profileWithTrueGeometry of it. The file must set every
// column's axisXMm, axisYMm, heightMm and linkMm; keys it leaves out keep the prototype's value.
// On a bad file: nullopt and `error` (file, line, the key, why: "file:line: key: reason", or "file: A.axisXMm:
// missing ..." when the file does not set a column's geometry).
std::optional<RobotProfile> loadTrueGeometry(const std::string& path, const RobotProfile& nominal, Error* error);

} // namespace delta
