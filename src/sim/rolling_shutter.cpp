#include "sim/rolling_shutter.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::sim {

void ApplyLineDelay(const SimOptions& o, std::vector<CameraCalibration>* cams) {
  for (CameraCalibration& c : *cams) {
    c.line_delay_s = o.line_delay_us / 1e6;
    if (c.line_delay_s * c.camera.height() >= 1.0 / c.rate_hz)
      throw ConfigError(fmt::format("simulator options: line delay {} us reads {} rows out in {} ms, longer than a "
                                    "frame at {} Hz", o.line_delay_us, c.camera.height(),
                                    1e3 * c.line_delay_s * c.camera.height(), c.rate_hz));
  }
}

SE3 BodyPoseAt(const MotionModel& motion, double t) { return motion.State(std::max(0.0, t)).T_W_B; }

bool ProjectAtRowTime(const MotionModel& motion, const CameraCalibration& cal, double t, const Vec3& p_W,
                      double min_depth_m, Vec2* uv, SE3* T_W_C) {
  constexpr int kMaxIterations = 10;
  constexpr double kConvergedPx = 1e-9;
  // Rows outside the image are clamped to it (a far-off projection must not ask for the pose
  // seconds away); inside it, the clamp does not change the fixed point.
  const double last_row = cal.camera.height() - 1.0;
  double row = 0.5 * last_row;
  for (int k = 0; k < kMaxIterations; ++k) {
    *T_W_C = BodyPoseAt(motion, t + cal.RowTimeOffsetS(row)) * cal.T_B_C;
    const Vec3 p_C = T_W_C->Inverse() * p_W;
    if (p_C.z() < min_depth_m || !cal.camera.Project(p_C, uv)) return false;
    if (!cal.rolling_shutter()) return true;
    const double next = std::clamp(uv->y(), 0.0, last_row);
    if (std::abs(next - row) < kConvergedPx) return true;
    row = next;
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
