// Estimator: initialization (static and stereo from the IMU's gravity, mono+IMU from structure
// from motion) and the PnP pose refinement of the visual-only mode.
#include "backend/estimator.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "backend/mono_initializer.h"
#include "backend/parameter_blocks.h"
#include "backend/pose_prior_factor.h"
#include "backend/speed_bias_prior_factor.h"
#include "core/log.h"

namespace dkvins::backend {
namespace {

// Rotation that maps the measured specific force direction (body up) onto world +z, yaw 0.
Mat3 GravityAlignedRotation(const Vec3& accel_mean_B) {
  const Vec3 up_B = accel_mean_B.normalized();
  Quat q = Quat::FromTwoVectors(up_B, Vec3::UnitZ());  // R_W_B * up_B = z
  // Remove yaw so the initial heading is 0 (yaw is unobservable).
  const Mat3 R = q.toRotationMatrix();
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::AngleAxisd(-yaw, Vec3::UnitZ()).toRotationMatrix() * R;
}

}  // namespace

bool Estimator::TryInitialize() {
  const int k = count_ - 1;
  imu::NavState s;
  bool at_rest = false;
  if (restart_state_) {
    s = *restart_state_;
    stats_.init_method = "restart from the last good state";
  } else if (UsesImu(options_.mode)) {
    // Need ~50 ms of IMU for gravity, and a second frame to see whether the images move.
    if (static_cast<int>(init_imu_.size()) < options_.init_min_imu_samples || k < 1) return false;
    Vec3 acc = Vec3::Zero(), gyr = Vec3::Zero();
    for (const auto& m : init_imu_) acc += m.accel, gyr += m.gyro;
    acc /= init_imu_.size();
    gyr /= init_imu_.size();
    double acc_var = 0, gyr_var = 0;
    for (const auto& m : init_imu_) acc_var += (m.accel - acc).squaredNorm(), gyr_var += (m.gyro - gyr).squaredNorm();
    acc_var /= init_imu_.size();
    gyr_var /= init_imu_.size();
    // At rest: the images do not move, the mean specific force is gravity, and the gyro reads
    // only its bias. Rotor vibration makes the accelerometer noisy, so its spread is only
    // bounded loosely.
    // Either the images confirm it, or the accelerometer is quiet enough on its own.
    const bool imu_at_rest = std::sqrt(acc_var) < options_.rest_max_accel_std &&
                             std::abs(acc.norm() - kGravityMps2) < options_.rest_gravity_tolerance &&
                             gyr.norm() < options_.rest_max_gyro;
    const bool is_static = imu_at_rest && (frames_[k].is_static || std::sqrt(acc_var) < options_.rest_quiet_accel_std);
    s.T_W_B = SE3(GravityAlignedRotation(acc), Vec3::Zero());
    if (is_static) {
      s.bg = gyr;  // at rest the gyro reads its bias
      at_rest = true;
      stats_.init_method = "static: gravity and gyro bias from " + std::to_string(init_imu_.size()) + " IMU samples";
    } else if (options_.mode == SensorMode::kMonoImu) {
      return TryInitializeMonoDynamic();
    } else {
      stats_.init_method = "moving start: gravity direction from the mean accelerometer, refined by the optimization";
    }
  } else {
    stats_.init_method = "stereo: first frame defines the world";
  }
  static_start_ = at_rest;
  restart_state_.reset();
  for (int i = 0; i <= k; ++i) SetState(i, s);  // older frames still in the window start there too
  if (UsesImu(options_.mode)) {
    Eigen::Matrix<double, 9, 1> mean;
    mean << s.v_W, s.bg, s.ba;
    init_prior_ = std::make_shared<SpeedBiasPriorFactor>(
        mean, static_start_ ? options_.init_velocity_sigma_static : options_.init_velocity_sigma_moving,
        options_.init_gyro_bias_sigma, options_.init_accel_bias_sigma);
    // Position and yaw are unobservable: pin them; roll/pitch get a loose prior only.
    init_pose_prior_ = std::make_shared<PosePriorFactor>(s.T_W_B, options_.init_position_sigma_m,
                                                         options_.init_roll_pitch_sigma_rad, options_.init_yaw_sigma_rad);
    init_prior_key_ = frames_[k].key;
  }
  state_ = InitState::kTracking;
  ++stats_.initializations;
  spdlog::info("estimator: initialized at t={} ({})", frames_[k].t, stats_.init_method);
  return true;
}

// Vision-only SfM over the window, then visual-inertial alignment for scale, gravity,
// velocities and gyro bias (see mono_initializer.h); the sliding window refines the rest.
bool Estimator::TryInitializeMonoDynamic() {
  state_ = InitState::kCollectingSfm;
  if (count_ < options_.window_size + 1) return false;
  if (ToSeconds(frames_[count_ - 1].t - frames_[0].t) < kMonoInitMinSpanS) return false;
  std::vector<std::shared_ptr<imu::Preintegration>> pres(count_);
  for (int k = 1; k < count_; ++k) {
    if (!frames_[k].pre) return false;
    pres[k] = frames_[k].pre;
  }
  MonoInitOptions mo;
  mo.sfm.focal_px = options_.focal_px;
  mo.max_interval_s = std::max(mo.max_interval_s, 2.0 * options_.max_keyframe_interval_s);
  ++stats_.dynamic_init_attempts;
  const SE3 T_B_C = PoseFromBlock(ext_[0]);
  std::vector<FrameKey> window;
  for (int k = 0; k < count_; ++k) window.push_back(frames_[k].key);
  const MonoInitResult r = InitializeMonoInertial(ObservationsFromTracks(features_, window), pres, T_B_C, mo);
  if (!r.ok) {
    stats_.last_init_failure = r.reason;
    spdlog::debug("estimator: dynamic mono initialization not yet possible: {}", r.reason);
    return false;
  }
  for (int k = 0; k < count_; ++k) {
    SetState(k, r.states[k]);
    if (k > 0) frames_[k].pre = r.preintegrations[k];
  }
  ApplyInitialDepths(r, T_B_C, window, &features_, options_.min_depth_m, options_.max_depth_m);
  stats_.init_method = fmt::format("dynamic: visual SfM over {} frames + visual-inertial alignment (scale {:.3f}, |g| {:.2f})",
                                   count_, r.scale, r.gravity_norm_linear);
  Eigen::Matrix<double, 9, 1> mean;
  mean << r.states[0].v_W, r.states[0].bg, r.states[0].ba;
  init_prior_ = std::make_shared<SpeedBiasPriorFactor>(mean, options_.init_velocity_sigma_sfm,
                                                       options_.init_gyro_bias_sigma, options_.init_accel_bias_sigma);
  init_pose_prior_ = std::make_shared<PosePriorFactor>(r.states[0].T_W_B, options_.init_position_sigma_m,
                                                       options_.init_roll_pitch_sigma_rad, options_.init_yaw_sigma_rad);
  init_prior_key_ = frames_[0].key;
  static_start_ = false;
  state_ = InitState::kTracking;
  ++stats_.initializations;
  spdlog::info("estimator: initialized at t={} ({})", frames_[count_ - 1].t, stats_.init_method);
  return true;
}

void Estimator::RefinePoseByPnP(int frame) {
  const CameraPoses cams = CurrentCameraPoses();
  const FrameKey key = frames_[frame].key;
  std::vector<cv::Point3d> pts;
  std::vector<cv::Point2d> obs;
  for (const auto& [id, t] : features_.tracks()) {
    if (!t.HasDepth() || t.anchor_key() >= key || t.obs.back().key != key) continue;
    const Vec3 p = FeatureManager::PointInWorld(t, cams);
    pts.emplace_back(p.x(), p.y(), p.z());
    obs.emplace_back(t.obs.back().xy0.x(), t.obs.back().xy0.y());
  }
  if (static_cast<int>(pts.size()) < options_.pnp_min_points) return;
  const SE3 T_C_W = cams.T_W_C0[frame].Inverse();
  cv::Mat rvec, tvec, R;
  cv::eigen2cv(Mat3(T_C_W.R()), R);
  cv::Rodrigues(R, rvec);
  cv::eigen2cv(Vec3(T_C_W.t()), tvec);
  std::vector<int> inliers;
  const bool ok = cv::solvePnPRansac(pts, obs, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec, true, 100,
                                     options_.pnp_reprojection_px / options_.focal_px, 0.99, inliers, cv::SOLVEPNP_ITERATIVE);
  if (!ok || static_cast<int>(inliers.size()) < options_.pnp_min_inliers) return;
  cv::Rodrigues(rvec, R);
  Mat3 Re;
  Vec3 te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(tvec, te);
  const SE3 T_W_C(Re.transpose(), -Re.transpose() * te);
  const SE3 T_pnp = T_W_C * PoseFromBlock(ext_[0]).Inverse();
  // A PnP pose far from the motion prediction is more likely a RANSAC failure than real motion.
  const SE3 T_pred = PoseFromBlock(frames_[frame].pose);
  const Vec6 d = T_pnp.Minus(T_pred);
  if (inliers.size() < pts.size() / 2 || d.head<3>().norm() > options_.pnp_max_translation_m ||
      d.tail<3>().norm() > options_.pnp_max_rotation_rad)
    return;
  PoseToBlock(T_pnp, frames_[frame].pose);
}

}  // namespace dkvins::backend
