// Pixel scales of the estimator and the front-end from the rig's calibration: a config that does
// not set estimator.focal_px or frontend.ransac_focal_px (SystemConfig::*_from_calibration) gets
// cam0's focal length at the image centre, so no constant of the EuRoC rig (460 px) is applied to
// a TUM-VI (190 px), UZH-FPV (278 px) or any other camera. RunVio applies it.
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "pipeline/system_config.h"

namespace dkvins::pipeline {

// Pixels per unit of normalized image coordinate on the optical axis (mean of d u / d x and
// d v / d y of the projection at (0, 0, 1)): fx for pinhole and Kannala-Brandt, fx / (1 + xi)
// for double sphere, fx for extended unified.
double FocalLengthAtCentre(const Camera& camera);

// Fills the scales the config left to the calibration from cams[0]; returns what it set, for the
// log ("" when nothing).
std::string ApplyCalibrationScales(SystemConfig* config, const std::vector<CameraCalibration>& cams);

}  // namespace dkvins::pipeline
