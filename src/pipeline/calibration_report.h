// What a run reports about the online calibration (backend/online_calibration.h): the
// "calibration" object of stats.json and OUT/calibration.yaml (final td, its per-keyframe
// history, the extrinsics and whether the motion excited them).
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "backend/estimator_options.h"
#include "backend/online_calibration.h"

namespace dkvins::pipeline {

nlohmann::json CalibrationJson(const backend::CalibrationStats& c);
// calibration.yaml text: td_s (t_imu = t_cam + td), td_history [[t (s, exact ns), td_s], ...]; stats.json gives t in ns, T_B_C per
// camera (row-major 4x4 as in sensor.yaml), the extrinsics status.
std::string CalibrationYaml(const backend::CalibrationStats& c);

}  // namespace dkvins::pipeline
