// Camera-clock offset of simulated data (SimOptions::cam_time_shift_ms), for the online time
// offset: images are rendered (features observed) at the true time t, their stamps read
// t + shift; IMU and ground truth keep the true (IMU) clock, so t_imu = t_cam + td with td = -shift.
#pragma once
#include <vector>

#include "core/feature_frame.h"
#include "core/time.h"
#include "sim/sim_options.h"

namespace dkvins::sim {

Timestamp CameraStampShiftNs(const SimOptions& o);
// stamps (true times) as the camera's clock writes them.
std::vector<Timestamp> CameraStamps(const SimOptions& o, const std::vector<Timestamp>& stamps);
// Moves every frame's stamp into the camera's clock.
void ShiftCameraStamps(const SimOptions& o, std::vector<FeatureFrame>* frames);

}  // namespace dkvins::sim
