#include "sim/camera_time_shift.h"

#include <cmath>

namespace dkvins::sim {

Timestamp CameraStampShiftNs(const SimOptions& o) { return static_cast<Timestamp>(std::llround(o.cam_time_shift_ms * 1e6)); }

std::vector<Timestamp> CameraStamps(const SimOptions& o, const std::vector<Timestamp>& stamps) {
  std::vector<Timestamp> out = stamps;
  for (Timestamp& t : out) t += CameraStampShiftNs(o);
  return out;
}

void ShiftCameraStamps(const SimOptions& o, std::vector<FeatureFrame>* frames) {
  for (FeatureFrame& f : *frames) f.t += CameraStampShiftNs(o);
}

}  // namespace dkvins::sim
