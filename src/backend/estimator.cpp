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


ceres::LinearSolverType LinearSolverType(const std::string& name) {
  if (name == "sparse_schur") return ceres::SPARSE_SCHUR;
  if (name == "sparse_normal_cholesky") return ceres::SPARSE_NORMAL_CHOLESKY;
  if (name == "iterative_schur") return ceres::ITERATIVE_SCHUR;
  return ceres::DENSE_SCHUR;  // EstimatorOptions::Check() admits only these names
}

}  // namespace

Estimator::Estimator(const EstimatorOptions& options, const std::vector<CameraCalibration>& cameras,
                     const ImuNoise& imu_noise)
    : options_(options), cameras_(cameras), imu_noise_(imu_noise), frames_(std::max(1, options.window_size + 1)) {
  const std::string err = options_.Check();
  if (!err.empty()) throw ConfigError("estimator options: " + err);
  if (cameras_.empty()) throw ConfigError("estimator needs at least one camera");
  if (UsesStereo(options_.mode) && cameras_.size() < 2)
    throw ConfigError("sensor mode " + ToString(options_.mode) + " needs two cameras");
  whitening_ = ObservationWhitening(cameras_, options_.focal_px, options_.pixel_sigma, options_.whiten_by_lens);
  imu_noise_.accel_noise_density *= options_.accel_noise_scale;
  imu_noise_.gyro_noise_density *= options_.gyro_noise_scale;
  for (int c = 0; c < 2; ++c) PoseToBlock(cameras_[std::min<size_t>(c, cameras_.size() - 1)].T_B_C, ext_[c]);
  td_[0] = options_.td_s;
  td_in_factors_ = options_.estimate_td || options_.td_s != 0.0;
  rolling_shutter_ = cameras_[0].rolling_shutter() || (UsesStereo(options_.mode) && cameras_[1].rolling_shutter());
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

int Estimator::WindowIndex(FrameKey key) const {
  for (int i = 0; i < count_; ++i)
    if (frames_[i].key == key) return i;
  throw Error(fmt::format("estimator: no window frame has key {}", key));
}

CameraPoses Estimator::CurrentCameraPoses() const {
  CameraPoses c;
  const SE3 T_B_C0 = PoseFromBlock(ext_[0]), T_B_C1 = PoseFromBlock(ext_[1]);
  for (int i = 0; i < count_; ++i) {
    const SE3 T = PoseFromBlock(frames_[i].pose);
    c.Add(frames_[i].key, T * T_B_C0, T * T_B_C1);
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
  cur.key = next_key_++;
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
  const int tracked = features_.AddFrame(cur.key, frame);
  if (k > 0) {
    int n = 0;
    const double moved = features_.MedianParallax(frames_[k - 1].key, cur.key, &n) * options_.focal_px;
    cur.is_static = n >= kMinFeaturesForParallax && moved < options_.static_parallax_px;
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
  const double parallax = features_.MeanParallax(frames_[k - 2].key, frames_[k - 1].key, R_Cb_Ca, &n) * options_.focal_px;
  // A keyframe at least every max_keyframe_interval_s keeps IMU intervals short at rest.
  const double span_s = ToSeconds(frames_[k - 1].t - frames_[k - 2].t);
  marginalize_old_ = tracked < options_.keyframe_min_tracked || n < options_.keyframe_min_tracked ||
                     parallax >= options_.keyframe_parallax_px || span_s > options_.max_keyframe_interval_s;
  // The frame that carries the initialization priors (speed/bias, gauge) stays a keyframe, so the
  // priors reach the marginalization prior when it leaves the window as the oldest frame (dropping
  // it as the second-newest would discard them).
  if (init_prior_key_ >= 0 && init_prior_key_ == frames_[k - 1].key) marginalize_old_ = true;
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
  while (count_ > 1) {
    features_.RemoveFrame(frames_[0].key, CurrentCameraPoses());
    frames_.Retire(0);
    --count_;
  }
  frames_[0].pre = nullptr;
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

void Estimator::BuildResiduals(std::vector<Residual>* out) {
  out->clear();
  const bool imu = UsesImu(options_.mode);
  auto loss = std::make_shared<ceres::CauchyLoss>(options_.robust_loss_px);
  if (prior_) out->push_back({std::make_shared<MarginalizationFactor>(prior_), nullptr, prior_->parameter_blocks()});
  if (imu && init_prior_ && init_prior_key_ >= 0) {
    FrameState& f = frames_[WindowIndex(init_prior_key_)];
    out->push_back({init_prior_, nullptr, {f.sb}});
    out->push_back({init_pose_prior_, nullptr, {f.pose}});
  }
  if (imu) {
    for (int k = 1; k < count_; ++k) {
      const auto& pre = frames_[k].pre;
      if (!pre || pre->dt() > kMaxImuFactorSpanS) continue;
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
          const double parallax = features_.MedianParallax(frames_[k - 1].key, frames_[k].key, &n) * options_.focal_px;
          if (n >= kMinFeaturesForParallax && parallax < options_.static_parallax_px)
            out->push_back({std::make_shared<ZeroMotionFactor>(options_.zero_motion_sigma_m, options_.zero_motion_sigma_rad),
                            nullptr, {frames_[k - 1].pose, frames_[k].pose}});
        }
  }
  AddVisualResiduals(loss, out);
}

// The window's state blocks in a fixed order (frames, then the calibration blocks): the order of
// the reduced system in both solvers.
std::vector<SolverState> Estimator::WindowStates() {
  const bool imu = UsesImu(options_.mode);
  std::vector<SolverState> states;
  for (int i = 0; i < count_; ++i) {
    states.push_back({frames_[i].pose, kPoseSize, true, !imu && i == 0});  // gauge of pure vision
    if (imu) states.push_back({frames_[i].sb, kSpeedBiasSize, false, false});
  }
  extrinsics_free_ = ExtrinsicsExcited();
  extrinsics_in_prior_ = extrinsics_in_prior_ || extrinsics_free_;
  for (int c = 0; c < 2; ++c)
    states.push_back({ext_[c], kPoseSize, true, !extrinsics_free_ || (c == 1 && !UsesStereo(options_.mode))});
  td_free_ = TimeOffsetExcited();
  if (td_in_factors_) states.push_back({td_, 1, false, !td_free_});
  return states;
}

void Estimator::Optimize() {
  const auto start = std::chrono::steady_clock::now();
  const std::vector<SolverState> states = WindowStates();
  BuildResiduals(&last_residuals_);
  const bool imu = UsesImu(options_.mode);
  if (imu || count_ > 1) {
    if (options_.solver == "ceres") {
      stats_.ceres_iterations += SolveWithCeres(states);
    } else {
      WindowSolverOptions wo;
      wo.max_iterations = options_.max_iterations;
      wo.max_time_s = options_.max_solver_time_s;
      stats_.ceres_iterations += SolveWindow(states, last_residuals_, wo).iterations;
    }
    if (state_covariance_) UpdateNewestCovariance(states);
  }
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

int Estimator::SolveWithCeres(const std::vector<SolverState>& states) {
  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.enable_fast_removal = false;
  ceres::Problem problem(popt);
  for (const SolverState& st : states) {
    problem.AddParameterBlock(st.x, st.size, st.pose ? &pose_manifold_ : nullptr);
    if (st.constant) problem.SetParameterBlockConstant(st.x);
  }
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
  ceres::Solver::Options so;
  so.linear_solver_type = LinearSolverType(options_.linear_solver);
  // Schur elimination of the inverse depths only (group 0), the states in the reduced system
  // (group 1). Left to itself Ceres also eliminates every other speed-bias block (they are an
  // independent set too), which mixes 15-row IMU rows into the eliminated part and forces its
  // generic SchurEliminator<-1,-1,-1>; with depths only, every eliminated row is a 2-row
  // reprojection and the <2,-1,-1> specialization runs (callgrind: see the closing note of issue 14).
  // Ceres wants every block of the problem in the ordering, constant ones included. Within a group
  // it orders blocks by address, and the window's blocks (frames_, on the heap) and the calibration
  // blocks (members) lie in an order that depends on the allocation history: with td or the
  // extrinsics free, a second run in the same process summed in another order. So every state
  // block gets its own group, in the order added; the depths are contiguous (above).
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double& d : depths) ordering->AddElementToGroup(&d, 0);
  int group = 1;
  for (const SolverState& st : states) ordering->AddElementToGroup(st.x, group++);
  if (!depths.empty() && ordering->NumElements() == problem.NumParameterBlocks()) so.linear_solver_ordering = ordering;
  so.trust_region_strategy_type = ceres::DOGLEG;
  so.max_num_iterations = options_.max_iterations;
  so.max_solver_time_in_seconds = options_.max_solver_time_s;
  so.num_threads = options_.num_threads;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  for (size_t i = 0; i < depths.size(); ++i) *depth_owner[i] = depths[i];
  return static_cast<int>(summary.iterations.size());
}

void Estimator::RemoveOutliers() {
  const CameraPoses cams = CurrentCameraPoses();
  RefreshFrameMotion();  // the window may have slid since the solve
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
    auto add = [&](int c, const SE3& T_W_C, const Vec2& xy) {
      const Vec3 p = T_W_C.Inverse() * p_W;
      err += p.z() > 1e-3 ? whitening_.NormalizedError(c, p.head<2>() / p.z(), xy) : 1e3;
      ++n;
    };
    for (const auto& o : t.obs) {
      const size_t i = cams.Index(o.key);
      if (o.key != t.anchor_key()) add(0, cams.T_W_C0[i], CorrectedXy(o, false, p_W));
      if (stereo && o.has_right) add(1, cams.T_W_C1[i], CorrectedXy(o, true, p_W));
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
  if (!std::isfinite(td_[0]) || std::abs(td_[0]) > kMaxTimeOffsetS) return "time offset estimate out of bounds";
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
  const FrameKey key = frames_[frame].key;
  int n = 0;
  for (const auto& [id, t] : features_.tracks())
    if (t.obs.back().key == key) ++n;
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
  if (!std::isfinite(td_[0]) || std::abs(td_[0]) > kMaxTimeOffsetS) td_[0] = options_.td_s;  // calibration survives otherwise
  features_.Clear();
  prior_.reset();
  extrinsics_in_prior_ = false;
  last_residuals_.clear();
  state_ = InitState::kWaiting;
  count_ = 0;
  bad_frames_ = 0;
  init_prior_key_ = -1;
  init_imu_.clear();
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
