// Rolling-shutter cameras in the simulator (SimOptions::line_delay_us, `dkvins sim --line-delay-us`):
// row v of an image stamped at true time t is exposed at t + CameraCalibration::RowTimeOffsetS(v)
// (the centre row at the stamp, camera/camera.h), so a feature is projected from the pose at its
// own row's time and a rendered image takes each row from the pose at that row's time.
#pragma once
#include <vector>

#include "camera/camera.h"
#include "sim/motion_model.h"
#include "sim/sim_options.h"

namespace dkvins::sim {

// Gives every camera of the rig o's line delay (what the sensor.yaml writers then write); call it
// after setting rate_hz. Throws ConfigError when the readout (height rows) does not fit a frame.
void ApplyLineDelay(const SimOptions& o, std::vector<CameraCalibration>* cams);

// Body pose at time t (s since the start), clamped to t >= 0 (the motion model starts there).
SE3 BodyPoseAt(const MotionModel& motion, double t);

// Raw pixel of p_W in camera cal (mounted at cal.T_B_C) of an image whose centre row is exposed at
// t (s since the start): the fixed point uv = Project(T_W_C(t + RowTimeOffsetS(uv.y)) p_W), reached
// by iterating on the row (each step shrinks the row error by line_delay * image speed in px/s, ~0.03
// at 30 us and 1000 px/s) until it moves by < 1e-9 px; rows outside the image are clamped to its
// first or last. T_W_C: the camera pose at the row found. False when the point is behind the camera
// (z < min_depth_m) or the projection fails; a global shutter projects once at t.
bool ProjectAtRowTime(const MotionModel& motion, const CameraCalibration& cal, double t, const Vec3& p_W,
                      double min_depth_m, Vec2* uv, SE3* T_W_C);

// Camera pose of each image row (height entries) of an image whose centre row is exposed at t.
std::vector<SE3> RowPoses(const MotionModel& motion, const CameraCalibration& cal, double t);

}  // namespace dkvins::sim
