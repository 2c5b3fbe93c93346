#include "sim/rolling_shutter.h"

#include <algorithm>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::sim {

void ApplyLineDelay(const SimOptions& o, std::vector<CameraCalibration>* cams) {
  for (CameraCalibration& c : *cams) {
    c.line_delay_s = 1e-6 * o.line_delay_us;
    if (c.line_delay_s * c.camera.height() >= 1.0 / c.rate_hz)
      throw ConfigError(fmt::format("simulator options: line delay {} us reads {} rows out in {} ms, longer than a "
                                    "frame at {} Hz", o.line_delay_us, c.camera.height(),
                                    1e3 * c.line_delay_s * c.camera.height(), c.rate_hz));
  }
}

SE3 BodyPoseAt(const MotionModel& motion, double t) { return motion.State(std::max(0.0, t)).T_W_B; }

bool ProjectAtRowTime(const MotionModel& motion, const CameraCalibration& cal, double t, const Vec3& p_W,
                      double min_depth_m, Vec2* uv, SE3* T_W_C) {
  constexpr int kIterations = 4;  // converged to << 1e-6 px at simulated speeds
  double row_dt = 0.0;
  for (int k = 0; k < (cal.rolling_shutter() ? kIterations : 1); ++k) {
    *T_W_C = BodyPoseAt(motion, t + row_dt) * cal.T_B_C;
    const Vec3 p_C = T_W_C->Inverse() * p_W;
    if (p_C.z() < min_depth_m || !cal.camera.Project(p_C, uv)) return false;
    row_dt = cal.RowTimeOffsetS(uv->y());
  }
  return true;
}

std::vector<SE3> RowPoses(const MotionModel& motion, const CameraCalibration& cal, double t) {
  std::vector<SE3> poses;
  poses.reserve(static_cast<size_t>(cal.camera.height()));
  for (int v = 0; v < cal.camera.height(); ++v) poses.push_back(BodyPoseAt(motion, t + cal.RowTimeOffsetS(v)) * cal.T_B_C);
  return poses;
}

}  // namespace dkvins::sim
