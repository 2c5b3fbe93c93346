#include "backend/estimator.h"
#include "core/elapsed.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "backend/imu_factor.h"
#include "backend/mono_initializer.h"
#include "backend/parameter_blocks.h"
#include "backend/pose_prior_factor.h"
#include "backend/reprojection_factors.h"
#include "backend/speed_bias_prior_factor.h"
#include "backend/stationary_factors.h"
#include "core/error.h"
#include "core/log.h"
#include "imu/imu_interval.h"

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

ceres::LinearSolverType LinearSolverType(const std::string& name) {
  if (name == "sparse_schur") return ceres::SPARSE_SCHUR;
  if (name == "sparse_normal_cholesky") return ceres::SPARSE_NORMAL_CHOLESKY;
  if (name == "iterative_schur") return ceres::ITERATIVE_SCHUR;
  return ceres::DENSE_SCHUR;  // EstimatorOptions::Check() admits only these names
}

}  // namespace

Estimator::Estimator(const EstimatorOptions& options, const std::vector<CameraCalibration>& cameras,
                     const ImuNoise& imu_noise)
    : options_(options), cameras_(cameras), imu_noise_(imu_noise) {
  const std::string err = options_.Check();
  if (!err.empty()) throw ConfigError("estimator options: " + err);
  if (cameras_.empty()) throw ConfigError("estimator needs at least one camera");
  if (UsesStereo(options_.mode) && cameras_.size() < 2)
    throw ConfigError("sensor mode " + ToString(options_.mode) + " needs two cameras");
  ReprojectionNoise noise;
  noise.focal_px = options_.focal_px;
  noise.sigma_px = options_.pixel_sigma;
  sqrt_info_ = noise.SqrtInformation();
  imu_noise_.accel_noise_density *= options_.accel_noise_scale;
  imu_noise_.gyro_noise_density *= options_.gyro_noise_scale;
  for (int c = 0; c < 2; ++c) PoseToBlock(cameras_[std::min<size_t>(c, cameras_.size() - 1)].T_B_C, ext_[c]);
  frames_.resize(options_.window_size + 1);
  td_[0] = options_.td_s;
  td_in_factors_ = options_.estimate_td || options_.td_s != 0.0;
  if (options_.estimate_td) td_prior_ = std::make_shared<TimeOffsetPriorFactor>(options_.td_s, options_.td_sigma_s);
  if (options_.estimate_extrinsics)
    for (int c = 0; c < 2; ++c)
      ext_prior_[c] = std::make_shared<PosePriorFactor>(PoseFromBlock(ext_[c]), options_.extrinsic_sigma_m,
                                                        options_.extrinsic_sigma_rad, options_.extrinsic_sigma_rad);
  stats_.calibration.td_estimated = options_.estimate_td;
  stats_.calibration.extrinsics_estimated = options_.estimate_extrinsics;
  if (options_.estimate_extrinsics)
    stats_.calibration.extrinsics_status = UsesImu(options_.mode) ? "not excited yet" : "fixed (needs an IMU mode)";
  UpdateCalibrationStats();
}

void Estimator::BufferImu(const ImuSamples& imu) {
  for (const auto& s : imu) {
    if (!imu_buffer_.empty() && s.t <= imu_buffer_.back().t) continue;  // overlap or out of order
    if (!imu::IsFinite(s)) continue;
    imu_buffer_.push_back(s);
    if (!initialized()) init_imu_.push_back(s);
  }
  // Keep the pre-initialization buffer to the newest init_imu_window_s.
  if (!init_imu_.empty()) {
    const Timestamp oldest = init_imu_.back().t - FromSeconds(options_.init_imu_window_s);
    auto first = std::find_if(init_imu_.begin(), init_imu_.end(), [&](const ImuSample& m) { return m.t >= oldest; });
    init_imu_.erase(init_imu_.begin(), first);
  }
}

double Estimator::ImuGapS(Timestamp t0, Timestamp t1) const {
  // Longest spacing between consecutive buffered samples over [t0, t1], counting from the last
  // sample at or before t0 and up to t1 (so IMU that stopped before t0 counts too).
  auto it = std::upper_bound(imu_buffer_.begin(), imu_buffer_.end(), t0,
                             [](Timestamp t, const ImuSample& s) { return t < s.t; });
  if (it == imu_buffer_.begin()) return ToSeconds(imu_buffer_.empty() ? t1 - t0 : std::max<Timestamp>(0, imu_buffer_.front().t - t0));
  Timestamp prev = std::prev(it)->t;
  double gap = 0.0;
  for (; it != imu_buffer_.end() && it->t <= t1; ++it) {
    gap = std::max(gap, ToSeconds(it->t - prev));
    prev = it->t;
  }
  return std::max(gap, ToSeconds(t1 - prev));
}

std::shared_ptr<imu::Preintegration> Estimator::Preintegrate(Timestamp t0, Timestamp t1, const FrameState& from) {
  const auto start = std::chrono::steady_clock::now();
  ImuSamples samples = imu::SamplesInInterval(imu_buffer_, t0, t1);
  if (samples.size() < 2) return nullptr;
  Eigen::Map<const Vec3> bg(from.sb + 3), ba(from.sb + 6);
  auto pre = std::make_shared<imu::Preintegration>(bg, ba, imu_noise_, options_.preintegration);
  pre->Add(samples);
  // Drop samples no longer needed (keep the last one at or before t1 for interpolation).
  auto keep = std::upper_bound(imu_buffer_.begin(), imu_buffer_.end(), t1,
                               [](Timestamp t, const ImuSample& s) { return t < s.t; });
  if (keep != imu_buffer_.begin()) --keep;
  imu_buffer_.erase(imu_buffer_.begin(), keep);
  stats_.preintegration_ms.push_back(MsSince(start));
  return pre->dt() > 0 ? pre : nullptr;
}

imu::NavState Estimator::StateOf(int i) const {
  imu::NavState s;
  s.T_W_B = PoseFromBlock(frames_[i].pose);
  s.v_W = Eigen::Map<const Vec3>(frames_[i].sb);
  s.bg = Eigen::Map<const Vec3>(frames_[i].sb + 3);
  s.ba = Eigen::Map<const Vec3>(frames_[i].sb + 6);
  return s;
}

void Estimator::SetState(int i, const imu::NavState& s) {
  PoseToBlock(s.T_W_B, frames_[i].pose);
  Eigen::Map<Vec3>(frames_[i].sb) = s.v_W;
  Eigen::Map<Vec3>(frames_[i].sb + 3) = s.bg;
  Eigen::Map<Vec3>(frames_[i].sb + 6) = s.ba;
}

CameraPoses Estimator::CurrentCameraPoses() const {
  CameraPoses c;
  const SE3 T_B_C0 = PoseFromBlock(ext_[0]), T_B_C1 = PoseFromBlock(ext_[1]);
  for (int i = 0; i < count_; ++i) {
    const SE3 T = PoseFromBlock(frames_[i].pose);
    c.T_W_C0.push_back(T * T_B_C0);
    c.T_W_C1.push_back(T * T_B_C1);
  }
  return c;
}

void Estimator::PredictNewest() {
  const int k = count_ - 1;
  if (k == 0) return;
  FrameState& cur = frames_[k];
  if (UsesImu(options_.mode) && cur.pre) {
    imu::NavState s = cur.pre->Predict(StateOf(k - 1));
    s.bg = StateOf(k - 1).bg;
    s.ba = StateOf(k - 1).ba;
    SetState(k, s);
    return;
  }
  // No IMU: constant velocity in the body frame.
  const SE3 T1 = PoseFromBlock(frames_[k - 1].pose);
  SE3 T = T1;
  if (k >= 2) {
    const SE3 T0 = PoseFromBlock(frames_[k - 2].pose);
    const double r = double(cur.t - frames_[k - 1].t) / std::max<double>(1.0, double(frames_[k - 1].t - frames_[k - 2].t));
    const Vec6 d = (T0.Inverse() * T1).Log();
    T = T1 * SE3::Exp(d * std::clamp(r, 0.0, 3.0));
  }
  PoseToBlock(T, cur.pose);
  std::copy(frames_[k - 1].sb, frames_[k - 1].sb + 9, cur.sb);
}

void Estimator::ProcessFrame(const FeatureFrame& frame, const ImuSamples& imu) {
  ++stats_.frames;
  if (count_ > 0 && frame.t <= frames_[count_ - 1].t) {
    spdlog::warn("estimator: frame at t={} ns is not after the previous frame ({} ns); skipped", frame.t,
                 frames_[count_ - 1].t);
    return;
  }
  if (UsesImu(options_.mode)) BufferImu(imu);
  if (keyframe_data_) {
    // Keep the observations of the frames in the window only.
    if (count_ == 0) frame_features_.clear();
    else frame_features_.erase(frame_features_.begin(), frame_features_.lower_bound(frames_[0].t));
    frame_features_[frame.t] = frame.features;
  }
  if (ImuGapForcesReset(frame.t)) return;
  const int tracked = AddToWindow(frame);
  DecideKeyframe(tracked);
  if (!StepInitialization()) return;
  SolveAndSlide();
  if (spdlog::should_log(spdlog::level::debug)) {
    const imu::NavState st = StateOf(count_ - 1);
    int with_depth = 0;
    for (const auto& [id, t] : features_.tracks()) with_depth += t.HasDepth();
    spdlog::debug("frame {}: p {:.4f} {:.4f} {:.4f} |v| {:.4f} bg {:.4f} ba {:.4f} window {} depth {} marg_old {}",
                  frame.t, st.T_W_B.t().x(), st.T_W_B.t().y(), st.T_W_B.t().z(), st.v_W.norm(), st.bg.norm(),
                  st.ba.norm(), count_, with_depth, marginalize_old_);
  }
}

bool Estimator::ImuGapForcesReset(Timestamp t) {
  // A long stretch without IMU (sensor dropout, clock jump) cannot be bridged by preintegration:
  // re-initialize rather than integrate a guess (the IMU-less frames get no estimate). The newest
  // frame in the window passed every check: the restart starts there.
  const int k = count_;
  if (!initialized() || k == 0 || !UsesImu(options_.mode)) return false;
  const double gap = ImuGapS(frames_[k - 1].t_imu, StateTime(t));
  if (gap <= options_.max_imu_gap_s) return false;
  Reset(fmt::format("no IMU samples for {:.2f} s (max_imu_gap_s {:.2f})", gap, options_.max_imu_gap_s), k - 1);
  return true;
}

int Estimator::AddToWindow(const FeatureFrame& frame) {
  CompleteNewestImu();
  const int k = count_;
  FrameState& cur = frames_[k];
  cur = FrameState();
  cur.t = frame.t;
  cur.t_imu = StateTime(frame.t);
  if (k > 0 && cur.t_imu <= frames_[k - 1].t_imu) cur.t_imu = frames_[k - 1].t_imu + 1;  // order kept
  cur.td_frame = ToSeconds(cur.t_imu - cur.t);
  if (k > 0 && UsesImu(options_.mode)) {
    cur.imu_end = imu_buffer_.empty() ? 0 : imu_buffer_.back().t;
    cur.pre = Preintegrate(frames_[k - 1].t_imu, cur.t_imu, frames_[k - 1]);
    if (!cur.pre) spdlog::warn("estimator: no IMU between {} and {} ns", frames_[k - 1].t, frame.t);
  }
  ++count_;
  const int tracked = features_.AddFrame(k, frame);
  if (k > 0) {
    int n = 0;
    const double moved = features_.MedianParallax(k - 1, k, &n) * options_.focal_px;
    cur.is_static = n >= 10 && moved < options_.static_parallax_px;
    stats_.static_frames += cur.is_static;
    spdlog::debug("frame {}: median parallax {:.3f} px over {} tracks{}", frame.t, moved, n, cur.is_static ? " (static)" : "");
  }
  return tracked;
}

void Estimator::DecideKeyframe(int tracked) {
  // Keyframe decision (VINS-style): the second-newest frame stays a keyframe if it moved
  // enough relative to the frame before it, or if tracking got thin.
  const int k = count_ - 1;
  marginalize_old_ = true;
  if (k < 2) return;
  int n = 0;
  Mat3 R_Cb_Ca = Mat3::Identity();
  if (options_.keyframe_parallax_rotation_compensated && initialized()) {
    // Frame k-1 holds its solved estimate, k-2 too: their camera rotations are known.
    const Mat3 R_B_C = PoseFromBlock(ext_[0]).R();
    const Mat3 R_W_Ca = PoseFromBlock(frames_[k - 2].pose).R() * R_B_C;
    const Mat3 R_W_Cb = PoseFromBlock(frames_[k - 1].pose).R() * R_B_C;
    R_Cb_Ca = R_W_Cb.transpose() * R_W_Ca;
  }
  const double parallax = features_.MeanParallax(k - 2, k - 1, R_Cb_Ca, &n) * options_.focal_px;
  // A keyframe at least every max_keyframe_interval_s keeps IMU intervals short at rest.
  const double span_s = ToSeconds(frames_[k - 1].t - frames_[k - 2].t);
  marginalize_old_ = tracked < options_.keyframe_min_tracked || n < options_.keyframe_min_tracked ||
                     parallax >= options_.keyframe_parallax_px || span_s > options_.max_keyframe_interval_s;
  // The frame that carries the initialization priors (speed/bias, gauge) stays a keyframe, so the
  // priors reach the marginalization prior when it leaves the window as the oldest frame (dropping
  // it as the second-newest would discard them).
  if (init_prior_frame_ == k - 1) marginalize_old_ = true;
}

bool Estimator::StepInitialization() {
  if (initialized()) {
    PredictNewest();
    if (!UsesImu(options_.mode)) RefinePoseByPnP(count_ - 1);
    return true;
  }
  if (TryInitialize()) return true;
  if (state_ == InitState::kCollectingSfm) {
    // Mono+IMU moving start: keep a window of keyframes for structure from motion.
    if (count_ == options_.window_size + 1) SlideWindow(marginalize_old_);
    return false;
  }
  // Keep only the newest frame until initialization succeeds.
  if (count_ > 1) {
    frames_[0] = frames_[count_ - 1];
    frames_[0].pre = nullptr;
    while (count_ > 1) {
      features_.RemoveFrame(0, CurrentCameraPoses());
      --count_;
    }
  }
  return false;
}

void Estimator::SolveAndSlide() {
  features_.Triangulate(CurrentCameraPoses(), options_.min_triangulation_angle_deg * M_PI / 180.0,
                        options_.min_depth_m, options_.max_depth_m);
  Optimize();
  const std::string failure = DetectFailure();
  if (!failure.empty()) {
    Reset(failure, count_ - 2);  // the newest frame failed; the one before it passed
    return;
  }
  // Marginalize with the residuals of this solve, then drop outliers (which frees their depth blocks).
  if (count_ == options_.window_size + 1) SlideWindow(marginalize_old_);
  last_residuals_.clear();
  RemoveOutliers();
}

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
                             std::abs(acc.norm() - 9.81) < options_.rest_gravity_tolerance &&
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
    init_prior_frame_ = k;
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
  if (ToSeconds(frames_[count_ - 1].t - frames_[0].t) < 1.0) return false;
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
  const MonoInitResult r = InitializeMonoInertial(ObservationsFromTracks(features_, count_), pres, T_B_C, mo);
  if (!r.ok) {
    stats_.last_init_failure = r.reason;
    spdlog::debug("estimator: dynamic mono initialization not yet possible: {}", r.reason);
    return false;
  }
  for (int k = 0; k < count_; ++k) {
    SetState(k, r.states[k]);
    if (k > 0) frames_[k].pre = r.preintegrations[k];
  }
  ApplyInitialDepths(r, T_B_C, &features_, options_.min_depth_m, options_.max_depth_m);
  stats_.init_method = fmt::format("dynamic: visual SfM over {} frames + visual-inertial alignment (scale {:.3f}, |g| {:.2f})",
                                   count_, r.scale, r.gravity_norm_linear);
  Eigen::Matrix<double, 9, 1> mean;
  mean << r.states[0].v_W, r.states[0].bg, r.states[0].ba;
  init_prior_ = std::make_shared<SpeedBiasPriorFactor>(mean, options_.init_velocity_sigma_sfm,
                                                       options_.init_gyro_bias_sigma, options_.init_accel_bias_sigma);
  init_pose_prior_ = std::make_shared<PosePriorFactor>(r.states[0].T_W_B, options_.init_position_sigma_m,
                                                       options_.init_roll_pitch_sigma_rad, options_.init_yaw_sigma_rad);
  init_prior_frame_ = 0;
  static_start_ = false;
  state_ = InitState::kTracking;
  ++stats_.initializations;
  spdlog::info("estimator: initialized at t={} ({})", frames_[count_ - 1].t, stats_.init_method);
  return true;
}

void Estimator::RefinePoseByPnP(int frame) {
  const CameraPoses cams = CurrentCameraPoses();
  std::vector<cv::Point3d> pts;
  std::vector<cv::Point2d> obs;
  for (const auto& [id, t] : features_.tracks()) {
    if (!t.HasDepth() || t.anchor() >= frame || t.obs.back().frame != frame) continue;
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

void Estimator::BuildResiduals(std::vector<Residual>* out) {
  out->clear();
  const bool imu = UsesImu(options_.mode);
  auto loss = std::make_shared<ceres::CauchyLoss>(options_.robust_loss_px);
  if (prior_) out->push_back({std::make_shared<MarginalizationFactor>(prior_), nullptr, prior_->parameter_blocks()});
  if (imu && init_prior_ && init_prior_frame_ >= 0 && init_prior_frame_ < count_) {
    out->push_back({init_prior_, nullptr, {frames_[init_prior_frame_].sb}});
    out->push_back({init_pose_prior_, nullptr, {frames_[init_prior_frame_].pose}});
  }
  if (imu) {
    for (int k = 1; k < count_; ++k) {
      const auto& pre = frames_[k].pre;
      if (!pre || pre->dt() > 10.0) continue;
      out->push_back({std::make_shared<ImuFactor>(pre), nullptr,
                      {frames_[k - 1].pose, frames_[k - 1].sb, frames_[k].pose, frames_[k].sb}});
    }
    if (options_.zero_velocity_update)
      for (int k = 1; k < count_; ++k)
        if (frames_[k].is_static) {
          out->push_back({std::make_shared<ZeroVelocityFactor>(options_.zero_velocity_sigma), nullptr, {frames_[k].sb}});
          // Frames k-1 and k (possibly far apart in time after merges) see the same image:
          // the platform did not move between them.
          int n = 0;
          const double parallax = features_.MedianParallax(k - 1, k, &n) * options_.focal_px;
          if (n >= 10 && parallax < options_.static_parallax_px)
            out->push_back({std::make_shared<ZeroMotionFactor>(options_.zero_motion_sigma_m, options_.zero_motion_sigma_rad),
                            nullptr, {frames_[k - 1].pose, frames_[k].pose}});
        }
  }
  AddVisualResiduals(loss, out);
}

void Estimator::Optimize() {
  const auto start = std::chrono::steady_clock::now();
  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.enable_fast_removal = false;
  ceres::Problem problem(popt);
  const bool imu = UsesImu(options_.mode);
  for (int i = 0; i < count_; ++i) {
    problem.AddParameterBlock(frames_[i].pose, 7, &pose_manifold_);
    if (imu) problem.AddParameterBlock(frames_[i].sb, 9);
  }
  extrinsics_free_ = ExtrinsicsExcited();
  for (int c = 0; c < 2; ++c) {
    problem.AddParameterBlock(ext_[c], 7, &pose_manifold_);
    if (!extrinsics_free_ || (c == 1 && !UsesStereo(options_.mode))) problem.SetParameterBlockConstant(ext_[c]);
  }
  td_free_ = TimeOffsetExcited();
  if (td_in_factors_) {
    problem.AddParameterBlock(td_, 1);
    if (!td_free_) problem.SetParameterBlockConstant(td_);
  }
  if (!imu) problem.SetParameterBlockConstant(frames_[0].pose);  // gauge of pure vision
  BuildResiduals(&last_residuals_);
  // The solve works on a contiguous copy of the inverse depths, in the residuals' order: Ceres
  // orders the blocks of an elimination group by address, and the tracks' own addresses depend on
  // the allocation history (two runs in one process would sum in different orders).
  std::vector<double*> depth_owner;
  std::unordered_map<const double*, size_t> depth_at;
  for (const auto& r : last_residuals_)
    for (size_t j = 0; j < r.blocks.size(); ++j)
      if (r.cost->parameter_block_sizes()[j] == 1 && r.blocks[j] != td_ &&
          depth_at.emplace(r.blocks[j], depth_owner.size()).second)
        depth_owner.push_back(r.blocks[j]);
  std::vector<double> depths(depth_owner.size());
  for (size_t i = 0; i < depths.size(); ++i) depths[i] = *depth_owner[i];
  std::vector<double*> blocks;
  for (const auto& r : last_residuals_) {
    blocks = r.blocks;
    for (size_t j = 0; j < blocks.size(); ++j)
      if (r.cost->parameter_block_sizes()[j] == 1 && r.blocks[j] != td_) blocks[j] = &depths[depth_at.at(r.blocks[j])];
    problem.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost.get()),
                             const_cast<ceres::LossFunction*>(r.loss.get()), blocks);
  }
  if (!imu && count_ == 1) return;
  ceres::Solver::Options so;
  so.linear_solver_type = LinearSolverType(options_.linear_solver);
  // Schur elimination of the inverse depths only (group 0), the states in the reduced system
  // (group 1). Left to itself Ceres also eliminates every other speed-bias block (they are an
  // independent set too), which mixes 15-row IMU rows into the eliminated part and forces its
  // generic SchurEliminator<-1,-1,-1>; with depths only, every eliminated row is a 2-row
  // reprojection and the <2,-1,-1> specialization runs (callgrind: see the closing note of issue 14).
  // Ceres wants every block of the problem in the ordering, constant ones included.
  problem.GetParameterBlocks(&blocks);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double* b : blocks) ordering->AddElementToGroup(b, problem.ParameterBlockSize(b) == 1 && b != td_ ? 0 : 1);
  if (ordering->GroupSize(0) > 0 && ordering->GroupSize(1) > 0) so.linear_solver_ordering = ordering;
  so.trust_region_strategy_type = ceres::DOGLEG;
  so.max_num_iterations = options_.max_iterations;
  so.max_solver_time_in_seconds = options_.max_solver_time_s;
  so.num_threads = options_.num_threads;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (size_t i = 0; i < depths.size(); ++i) *depth_owner[i] = depths[i];
  stats_.ceres_iterations += static_cast<int>(summary.iterations.size());
  UpdateCalibrationStats();
  // Repropagate preintegrations whose bias estimate moved far from its linearization point.
  if (imu)
    for (int k = 1; k < count_; ++k) {
      auto& pre = frames_[k].pre;
      const imu::NavState s = StateOf(k - 1);
      if (pre && pre->NeedsRepropagation(s.bg, s.ba)) {
        auto fresh = std::make_shared<imu::Preintegration>(*pre);
        fresh->Repropagate(s.bg, s.ba);
        pre = fresh;
      }
    }
  stats_.optimization_ms.push_back(MsSince(start));
}

void Estimator::RemoveOutliers() {
  const CameraPoses cams = CurrentCameraPoses();
  RefreshAngularRates();  // the window may have slid since the solve
  const bool stereo = UsesStereo(options_.mode);
  const double thr = options_.outlier_threshold_px / options_.focal_px;
  std::vector<FeatureId> bad;
  for (auto& [id, t] : features_.tracks()) {
    if (!t.HasDepth()) continue;
    if (!(t.inv_depth > 1.0 / options_.max_depth_m) || t.inv_depth > 1.0 / options_.min_depth_m) {
      t.inv_depth = -1.0;  // re-triangulate later
      continue;
    }
    const Vec3 p_W = FeatureManager::PointInWorld(t, cams);
    double err = 0;
    int n = 0;
    auto add = [&](const SE3& T_W_C, const Vec2& xy) {
      const Vec3 p = T_W_C.Inverse() * p_W;
      err += p.z() > 1e-3 ? (p.head<2>() / p.z() - xy).norm() : 1e3;
      ++n;
    };
    for (const auto& o : t.obs) {
      if (o.frame != t.anchor()) add(cams.T_W_C0[o.frame], CorrectedXy(o, false, p_W));
      if (stereo && o.has_right) add(cams.T_W_C1[o.frame], CorrectedXy(o, true, p_W));
    }
    if (n > 0 && err / n > thr) bad.push_back(id);
  }
  for (FeatureId id : bad) features_.RemoveTrack(id);
}

std::string Estimator::DetectFailure() {
  // Tracking loss: few features observed in the newest frame, several frames in a row.
  // (Not "with depth": at rest a monocular system triangulates nothing, yet tracks fine.)
  if (FeaturesObservedIn(count_ - 1) < options_.min_features_for_tracking)
    ++bad_frames_;
  else
    bad_frames_ = 0;
  const int k = count_ - 1;
  for (int i = 0; i < count_; ++i) {
    for (double v : frames_[i].pose)
      if (!std::isfinite(v)) return "non-finite pose";
    for (double v : frames_[i].sb)
      if (!std::isfinite(v)) return "non-finite velocity or bias";
  }
  if (!std::isfinite(td_[0]) || std::abs(td_[0]) > 1.0) return "time offset estimate out of bounds";
  const imu::NavState s = StateOf(k);
  if (UsesImu(options_.mode)) {
    if (s.v_W.norm() > options_.max_speed_mps) return "implausible speed " + std::to_string(s.v_W.norm()) + " m/s";
    if (s.ba.norm() > options_.max_accel_bias) return "accelerometer bias jumped to " + std::to_string(s.ba.norm());
    if (s.bg.norm() > options_.max_gyro_bias) return "gyroscope bias jumped to " + std::to_string(s.bg.norm());
  }
  if (k > 0) {
    const double jump = (s.T_W_B.t() - StateOf(k - 1).T_W_B.t()).norm();
    if (jump > options_.max_position_jump_m) return "position jumped by " + std::to_string(jump) + " m";
  }
  if (bad_frames_ > options_.max_bad_frames)
    return "too few tracked features for " + std::to_string(bad_frames_) + " frames";
  return "";
}

int Estimator::FeaturesObservedIn(int frame) const {
  int n = 0;
  for (const auto& [id, t] : features_.tracks())
    if (t.obs.back().frame == frame) ++n;
  return n;
}

void Estimator::Reset(const std::string& reason, int newest_good) {
  spdlog::warn("estimator: failure detected ({}), re-initializing", reason);
  ++stats_.resets;
  ++segment_;
  stats_.reset_reasons.push_back(reason);
  // Restart from the last frame that passed the checks, so the trajectory stays continuous.
  if (newest_good >= 0 && newest_good < count_) {
    imu::NavState s = StateOf(newest_good);
    s.v_W.setZero();
    s.bg.setZero();
    s.ba.setZero();
    if (s.T_W_B.t().allFinite() && s.T_W_B.so3().coeffs().allFinite()) restart_state_ = s;
  }
  if (!std::isfinite(td_[0]) || std::abs(td_[0]) > 1.0) td_[0] = options_.td_s;  // calibration survives otherwise
  features_.Clear();
  prior_.reset();
  last_residuals_.clear();
  state_ = InitState::kWaiting;
  count_ = 0;
  bad_frames_ = 0;
  init_prior_frame_ = -1;
  init_imu_.clear();
}

void Estimator::SlideWindow(bool marginalize_old) {
  const auto start = std::chrono::steady_clock::now();
  if (marginalize_old)
    MarginalizeOldest();
  else
    MarginalizeSecondNewest();
  stats_.marginalization_ms.push_back(MsSince(start));
}

void Estimator::MarginalizeOldest() {
  // 1. Linearize every residual touching frame 0 (and features anchored there) into a prior.
  std::unordered_set<const double*> drop = {frames_[0].pose, frames_[0].sb};
  for (auto& [id, t] : features_.tracks())
    if (t.anchor() == 0) drop.insert(&t.inv_depth);
  MarginalizationInfo info;
  for (const auto& r : last_residuals_) {
    std::vector<int> idx;
    for (size_t b = 0; b < r.blocks.size(); ++b)
      if (drop.count(r.blocks[b])) idx.push_back(static_cast<int>(b));
    if (!idx.empty()) info.AddResidualBlock(r.cost, r.loss, r.blocks, idx);
  }
  std::shared_ptr<MarginalizationPrior> prior;
  if (options_.marginalization_prior && info.num_residual_blocks() > 0) {
    try {
      prior = info.Marginalize();
    } catch (const Error& e) {
      spdlog::warn("estimator: marginalization failed ({}); prior dropped", e.what());
    }
  }
  // 2. Shift the window by one frame.
  const CameraPoses before = CurrentCameraPoses();
  if (initialized()) {
    finished_.push_back({frames_[0].t_imu, PoseFromBlock(frames_[0].pose)});
    stats_.calibration.td_history.emplace_back(frames_[0].t_imu, td_[0]);
    if (keyframe_data_) finished_data_.push_back(MakeKeyframeData(0, before));
    ++stats_.keyframes;
  }
  for (int i = 0; i + 1 < count_; ++i) {
    frames_[i].t = frames_[i + 1].t;
    frames_[i].t_imu = frames_[i + 1].t_imu;
    frames_[i].td_frame = frames_[i + 1].td_frame;
    frames_[i].imu_end = frames_[i + 1].imu_end;
    std::copy(frames_[i + 1].pose, frames_[i + 1].pose + 7, frames_[i].pose);
    std::copy(frames_[i + 1].sb, frames_[i + 1].sb + 9, frames_[i].sb);
    frames_[i].pre = frames_[i + 1].pre;
    frames_[i].is_static = frames_[i + 1].is_static;
  }
  frames_[0].pre = nullptr;
  --count_;
  features_.RemoveFrame(0, before);
  if (init_prior_frame_ >= 0) --init_prior_frame_;  // frame 0's prior now lives in prior_
  // 3. Re-point the prior to the shifted blocks.
  std::vector<std::pair<int, int>> moved;
  for (int i = 1; i <= count_; ++i) moved.emplace_back(i, i - 1);
  AdoptPrior(prior, moved);
}

void Estimator::AdoptPrior(std::shared_ptr<MarginalizationPrior> prior,
                           const std::vector<std::pair<int, int>>& old_to_new_frame) {
  prior_.reset();
  last_residuals_.clear();
  if (!prior) return;
  std::unordered_map<const double*, double*> remap;
  for (const auto& [from, to] : old_to_new_frame) {
    remap[frames_[from].pose] = frames_[to].pose;
    remap[frames_[from].sb] = frames_[to].sb;
  }
  remap[ext_[0]] = ext_[0];
  remap[ext_[1]] = ext_[1];
  remap[td_] = td_;
  try {
    prior->Remap(remap);
    prior_ = std::move(prior);
  } catch (const Error& e) {
    spdlog::warn("estimator: prior remap failed ({}); prior dropped", e.what());
  }
}

void Estimator::MarginalizeSecondNewest() {
  const int s = count_ - 2, n = count_ - 1;
  std::shared_ptr<MarginalizationPrior> prior = prior_;
  // Only the prior links the dropped frame's state once its visual terms are discarded.
  if (prior_) {
    const auto& blocks = prior_->parameter_blocks();
    const bool involved = std::find(blocks.begin(), blocks.end(), frames_[s].pose) != blocks.end() ||
                          std::find(blocks.begin(), blocks.end(), frames_[s].sb) != blocks.end();
    if (involved) {
      MarginalizationInfo info;
      std::vector<int> idx;
      for (size_t b = 0; b < blocks.size(); ++b)
        if (blocks[b] == frames_[s].pose || blocks[b] == frames_[s].sb) idx.push_back(static_cast<int>(b));
      info.AddResidualBlock(std::make_shared<MarginalizationFactor>(prior_), nullptr, blocks, idx);
      try {
        prior = info.Marginalize();
      } catch (const Error& e) {
        spdlog::warn("estimator: marginalization failed ({}); prior dropped", e.what());
        prior = nullptr;
      }
    }
  }
  // Merge the two IMU intervals (s-1 -> s -> n) into one.
  if (frames_[s].pre && frames_[n].pre) {
    auto merged = std::make_shared<imu::Preintegration>(frames_[s].pre->bg_lin(), frames_[s].pre->ba_lin(),
                                                        imu_noise_, options_.preintegration);
    merged->Add(frames_[s].pre->samples());
    const auto& second = frames_[n].pre->samples();
    for (size_t i = 1; i < second.size(); ++i) merged->Add(second[i]);
    frames_[n].pre = merged;
  } else if (UsesImu(options_.mode)) {
    frames_[n].pre = nullptr;
  }
  const CameraPoses before = CurrentCameraPoses();
  frames_[s].t = frames_[n].t;
  frames_[s].t_imu = frames_[n].t_imu;
  frames_[s].td_frame = frames_[n].td_frame;
  frames_[s].imu_end = frames_[n].imu_end;
  std::copy(frames_[n].pose, frames_[n].pose + 7, frames_[s].pose);
  std::copy(frames_[n].sb, frames_[n].sb + 9, frames_[s].sb);
  frames_[s].pre = frames_[n].pre;
  frames_[s].is_static = frames_[n].is_static;
  if (init_prior_frame_ == s) init_prior_frame_ = -1;
  if (init_prior_frame_ == n) init_prior_frame_ = s;
  --count_;
  features_.RemoveFrame(s, before);
  std::vector<std::pair<int, int>> moved;
  for (int i = 0; i < s; ++i) moved.emplace_back(i, i);
  moved.emplace_back(n, s);
  AdoptPrior(prior, moved);
}

std::optional<StampedPose> Estimator::LatestPose() const {
  if (!initialized() || count_ == 0) return std::nullopt;
  return StampedPose{frames_[count_ - 1].t_imu, PoseFromBlock(frames_[count_ - 1].pose)};
}

std::optional<imu::NavState> Estimator::LatestState() const {
  if (!initialized() || count_ == 0) return std::nullopt;
  return StateOf(count_ - 1);
}

std::vector<StampedPose> Estimator::TakeFinishedKeyframes() {
  std::vector<StampedPose> out;
  out.swap(finished_);
  return out;
}

KeyframeData Estimator::MakeKeyframeData(int frame, const CameraPoses& cams) const {
  KeyframeData kd;
  kd.t = frames_[frame].t_imu;
  kd.t_cam = frames_[frame].t;
  kd.T_W_B = PoseFromBlock(frames_[frame].pose);
  kd.segment = segment_;
  const auto it = frame_features_.find(frames_[frame].t);
  if (it == frame_features_.end()) return kd;
  const auto& tracks = features_.tracks();
  for (const TrackedFeature& f : it->second) {
    KeyframeFeature kf;
    kf.id = f.id;
    kf.uv0 = f.uv0;
    kf.xy0 = f.xy0;
    const auto t = tracks.find(f.id);
    if (t != tracks.end() && t->second.HasDepth()) {
      kf.p_W = FeatureManager::PointInWorld(t->second, cams);
      kf.has_point = kf.p_W.allFinite();
    }
    kd.features.push_back(kf);
  }
  return kd;
}

std::vector<KeyframeData> Estimator::TakeFinishedKeyframeData() {
  std::vector<KeyframeData> out;
  out.swap(finished_data_);
  return out;
}

std::vector<KeyframeData> Estimator::WindowKeyframeData() const {
  std::vector<KeyframeData> out;
  if (!initialized() || !keyframe_data_) return out;
  const CameraPoses cams = CurrentCameraPoses();
  for (int i = 0; i < count_; ++i) out.push_back(MakeKeyframeData(i, cams));
  return out;
}

std::vector<StampedPose> Estimator::WindowKeyframes() const {
  std::vector<StampedPose> out;
  if (!initialized()) return out;
  for (int i = 0; i < count_; ++i) out.push_back({frames_[i].t_imu, PoseFromBlock(frames_[i].pose)});
  return out;
}

}  // namespace dkvins::backend
