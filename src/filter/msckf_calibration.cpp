// Msckf: the online calibration states (camera-IMU time offset td and extrinsics T_B_C), their
// start, the clone's td Jacobian and what the run reports (backend::CalibrationStats, written to
// OUT/calibration.yaml and stats.json by the pipeline as for the sliding window).
#include <algorithm>

#include <cmath>

#include "core/log.h"
#include "backend/online_calibration.h"
#include "filter/imu_propagation.h"
#include "filter/msckf.h"

namespace dkvins::filter {

void Msckf::StartCalibration() {
  // The initializer (sliding window) estimated td and the extrinsics with the same options: its
  // values, with the prior sigmas (its window is short), else the options' and sensor.yaml's.
  s_.td = options_.td_s;
  s_.T_B_C.clear();
  for (const auto& c : cameras_) s_.T_B_C.push_back(c.T_B_C);
  if (init_) {
    const backend::CalibrationStats& ic = init_->stats().calibration;
    if (options_.estimate_td) s_.td = init_->time_offset_s();
    if (options_.estimate_extrinsics)
      for (size_t k = 0; k < std::min(ic.T_B_C.size(), s_.T_B_C.size()); ++k) s_.T_B_C[k] = ic.T_B_C[k];
    auto& h = stats_.calibration.td_history;
    h.insert(h.end(), ic.td_history.begin(), ic.td_history.end());
  }
  s_.td_in_state = options_.estimate_td;
  s_.extrinsics_in_state = options_.estimate_extrinsics ? (stereo_ ? 2 : 1) : 0;
  const int n = s_.CalibrationDim();
  if (n == 0) return;
  VecX var(n);
  if (s_.td_in_state) var(0) = options_.td_sigma_s * options_.td_sigma_s;
  for (int c = 0; c < s_.extrinsics_in_state; ++c) {
    const int e = s_.ExtrinsicIndex(c) - kImuDim;
    var.segment<3>(e).setConstant(options_.extrinsic_sigma_rad * options_.extrinsic_sigma_rad);
    var.segment<3>(e + 3).setConstant(options_.extrinsic_sigma_m * options_.extrinsic_sigma_m);
  }
  MatX P = MatX::Zero(kImuDim + n, kImuDim + n);
  P.topLeftCorner<kImuDim, kImuDim>() = s_.P.topLeftCorner<kImuDim, kImuDim>();
  P.bottomRightCorner(n, n) = var.asDiagonal();
  s_.P = std::move(P);
}

Timestamp Msckf::StateTime(Timestamp t_cam) const {
  if (!td_active_) return t_cam;
  return std::max(t_cam + FromSeconds(s_.td), s_.imu.t + 1);  // the filter time only moves forward
}

void Msckf::CloneNewestState(Timestamp t_cam, const Vec3& gyro) {
  s_.AugmentClone(t_cam, s_.td_in_state ? CloneTimeJacobian(s_.imu, gyro) : Vec6::Zero());
  s_.clones.back().w_B = gyro - s_.imu.bg;  // the rates for rolling-shutter row times (Clone::PoseAfter)
  s_.clones.back().v_W = s_.imu.v_W;
}

Timestamp Msckf::ImuClockStamp(Timestamp t_cam) const {
  if (init_) return init_->ImuClockStamp(t_cam);
  for (const Clone& c : s_.clones)
    if (c.t_cam == t_cam) return c.t;
  return td_active_ ? t_cam + FromSeconds(s_.td) : t_cam;
}

void Msckf::RecordKeyframeTd(Timestamp t) {
  if (options_.estimate_td) stats_.calibration.td_history.emplace_back(t, s_.td);
  if (s_.td_in_state) spdlog::debug("msckf: td {:.3f} ms +- {:.3f} ms at t={}", s_.td * 1e3, std::sqrt(s_.P(s_.TdIndex(), s_.TdIndex())) * 1e3, t);
}

bool Msckf::ExtrinsicTranslationsExcited() const {
  std::vector<Mat3> R;
  for (const Clone& c : s_.clones) R.push_back(c.T_W_B.R());
  return backend::SecondAxisRotationDeg(R) >= options_.extrinsic_min_rotation_deg;
}

void Msckf::UpdateCalibrationStats() {
  backend::CalibrationStats& c = stats_.calibration;
  c.td_estimated = options_.estimate_td;
  c.td_s = s_.td;
  c.extrinsics_estimated = options_.estimate_extrinsics;
  c.T_B_C.assign(s_.T_B_C.begin(), s_.T_B_C.begin() + std::min<size_t>(2, s_.T_B_C.size()));
  if (s_.extrinsics_in_state == 0) return;
  // Per filter frame ("solves" of the window): released = the translations estimated too.
  if (extrinsic_translations_free_) {
    ++c.solves_extrinsics_released;
    c.extrinsics_status = "estimated";
    return;
  }
  ++c.solves_extrinsics_fixed;
  if (c.solves_extrinsics_released > 0) return;
  c.extrinsics_status =
      s_.extrinsics_in_state == 1
          ? "rotations estimated; translations not excited: the clones never rotated about two axes (fixed at sensor.yaml)"
          : "rotations and cam0's translation against cam1 estimated; the rig's translation not excited: the clones "
            "never rotated about two axes (cam1's fixed at sensor.yaml)";
}

}  // namespace dkvins::filter
