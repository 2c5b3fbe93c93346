#include "filter/msckf.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/elapsed.h"
#include "core/error.h"
#include "core/log.h"
#include "filter/handover_covariance.h"
#include "filter/imu_propagation.h"
#include "imu/imu_interval.h"

namespace dkvins::filter {

Msckf::Msckf(const backend::EstimatorOptions& options, const MsckfOptions& msckf,
             const std::vector<CameraCalibration>& cameras, const ImuNoise& imu_noise)
    : options_(options), msckf_(msckf), cameras_(cameras), raw_noise_(imu_noise), noise_(imu_noise) {
  std::string err = options_.Check();
  if (!err.empty()) throw ConfigError("estimator options: " + err);
  err = msckf_.Check();
  if (!err.empty()) throw ConfigError("msckf options: " + err);
  if (!backend::UsesImu(options_.mode))
    throw ConfigError("estimator.type msckf needs an IMU mode (stereo_imu or mono_imu), got " + ToString(options_.mode));
  if (cameras_.empty()) throw ConfigError("msckf needs at least one camera");
  stereo_ = backend::UsesStereo(options_.mode);
  if (stereo_ && cameras_.size() < 2) throw ConfigError("sensor mode stereo_imu needs two cameras");
  td_active_ = options_.estimate_td || options_.td_s != 0.0;
  whitening_ = backend::ObservationWhitening(cameras_, options_.focal_px, msckf_.pixel_sigma, options_.whiten_by_lens);
  noise_.accel_noise_density *= options_.accel_noise_scale;
  noise_.gyro_noise_density *= options_.gyro_noise_scale;
  init_ = std::make_unique<backend::Estimator>(options_, cameras_, raw_noise_);
}

void Msckf::BufferImu(const ImuSamples& imu) {
  for (const auto& m : imu) {
    if (!imu_buffer_.empty() && m.t <= imu_buffer_.back().t) continue;
    if (imu::IsFinite(m)) imu_buffer_.push_back(m);
  }
  if (init_) {  // the initializer keeps its own; here only what the filter start needs
    const Timestamp oldest = imu_buffer_.empty() ? 0 : imu_buffer_.back().t - 1'000'000'000;
    imu_buffer_.erase(imu_buffer_.begin(), std::lower_bound(imu_buffer_.begin(), imu_buffer_.end(), oldest,
                                                            [](const ImuSample& m, Timestamp t) { return m.t < t; }));
    return;
  }
  // Keep one sample at or before the filter time (the interpolation needs it).
  if (imu_buffer_.size() > 2) {
    auto first = std::upper_bound(imu_buffer_.begin(), imu_buffer_.end(), s_.imu.t,
                                  [](Timestamp t, const ImuSample& m) { return t < m.t; });
    if (first != imu_buffer_.begin()) --first;
    imu_buffer_.erase(imu_buffer_.begin(), first);
  }
}

void Msckf::ProcessFrame(const FeatureFrame& frame, const ImuSamples& imu) {
  ++stats_.frames;
  BufferImu(imu);
  if (init_) {
    StepInitializer(frame, imu);
    return;
  }
  if (frame.t <= last_cam_t_) return;  // repeated or out-of-order frame
  const Vec3 previous_position = s_.imu.p_W;
  const auto t0 = std::chrono::steady_clock::now();
  const Timestamp t_state = StateTime(frame.t);
  // The IMU is given up to the camera stamp: beyond it (td > 0) the newest sample is held.
  if (!imu::CoversInterval(imu_buffer_, s_.imu.t, std::max(s_.imu.t, std::min(t_state, frame.t)))) {
    // A short dropout: wait for the IMU (the frame is skipped); a long one restarts.
    if (ToSeconds(frame.t - s_.imu.t) <= options_.max_imu_gap_s) return;
    Restart(fmt::format("no IMU for {:.3f} s up to frame t={}", ToSeconds(frame.t - s_.imu.t), frame.t));
    return;
  }
  Vec3 gyro = Vec3::Zero();
  if (!Propagate(t_state, &gyro)) {
    Restart(fmt::format("no IMU for {:.3f} s before frame t={}", LongestImuGapS(t_state), frame.t));
    return;
  }
  last_cam_t_ = frame.t;
  stats_.preintegration_ms.push_back(MsSince(t0));
  const auto t1 = std::chrono::steady_clock::now();
  extrinsic_translations_free_ = false;  // UpdateWithFeatures decides
  if (msckf_.zero_velocity_update && IsStatic(frame) && ZeroVelocityUpdate()) {
    ++stats_.static_frames;
  } else {
    CloneNewestState(frame.t, gyro);
    clone_features_[s_.clones.back().t] = frame.features;
    AddObservations(frame);
    UpdateWithFeatures(frame);
  }
  stats_.optimization_ms.push_back(MsSince(t1));
  const auto t2 = std::chrono::steady_clock::now();
  MarginalizeOldestClones();
  stats_.marginalization_ms.push_back(MsSince(t2));
  UpdateCalibrationStats();
  prev_xy_.clear();
  for (const auto& f : frame.features) prev_xy_[f.id] = f.xy0;
  const std::string failure = DetectFailure(previous_position, static_cast<int>(frame.features.size()));
  if (!failure.empty()) Restart(failure);
}

// The sliding window initializes (and tracks a few frames); its newest state seeds the filter.
void Msckf::StepInitializer(const FeatureFrame& frame, const ImuSamples& imu) {
  // The hand-over frame's covariance (handover_covariance.h) is computed with its solve.
  if (msckf_.init_covariance_from_window && init_->initialized() &&
      init_tracked_frames_ + 1 >= msckf_.init_settle_frames)
    init_->EnableStateCovariance(true);
  init_->ProcessFrame(frame, imu);
  for (const auto& k : init_->TakeFinishedKeyframes()) finished_.push_back(k);
  for (auto& kd : init_->TakeFinishedKeyframeData()) {
    kd.segment = segment_;
    finished_data_.push_back(std::move(kd));
  }
  if (!init_->initialized()) {
    init_tracked_frames_ = 0;
    return;
  }
  if (++init_tracked_frames_ < msckf_.init_settle_frames) return;
  const auto x = init_->LatestState();
  const auto pose = init_->LatestPose();
  if (!x || !pose) return;
  // The initializer's window becomes final: its keyframes are handed on as they are.
  for (const auto& k : init_->WindowKeyframes())
    if (k.t != pose->t) finished_.push_back(k);
  if (keyframe_data_)
    for (auto& kd : init_->WindowKeyframeData())
      if (kd.t != pose->t) {
        kd.segment = segment_;
        finished_data_.push_back(std::move(kd));
      }
  const auto& st = init_->stats();
  stats_.init_method = st.init_method + fmt::format(" (sliding window, {} frames), then msckf", init_tracked_frames_);
  stats_.dynamic_init_attempts += st.dynamic_init_attempts;
  stats_.last_init_failure = st.last_init_failure;
  std::optional<backend::Mat15> window_covariance;
  if (msckf_.init_covariance_from_window) window_covariance = init_->LatestStateCovariance();
  if (msckf_.init_covariance_from_window && !window_covariance)
    spdlog::warn("msckf: no initializer covariance at the hand-over; starting from msckf.init_*_sigma");
  StartFromState(*x, pose->t, window_covariance);
}

void Msckf::StartFromState(const imu::NavState& x, Timestamp t, const std::optional<backend::Mat15>& window_covariance) {
  s_ = FilterState();
  s_.imu = ImuState::FromNavState(t, x);
  s_.imu_fej = s_.imu;
  s_.P = window_covariance ? HandoverCovariance(s_.imu.R_W_B, window_covariance, msckf_)
                           : FixedHandoverCovariance(s_.imu.R_W_B, msckf_);
  StartCalibration();  // reads the initializer's estimates
  last_cam_t_ = td_active_ ? t - FromSeconds(s_.td) : t;
  tracks_.clear();
  points_.clear();
  clone_features_.clear();
  last_keyframe_xy_.clear();
  prev_xy_.clear();
  bad_frames_ = 0;
  init_.reset();
  init_tracked_frames_ = 0;
  ++stats_.initializations;
  const auto sd = s_.P.diagonal().cwiseSqrt();
  spdlog::info("msckf: filter started at t={} ({}); sigma tilt {:.4f} {:.4f} rad, v {:.4f} m/s, ba {:.4f} {:.4f} {:.4f} m/s^2",
               t, stats_.init_method, sd(0), sd(1), sd.segment<3>(6).norm(), sd(12), sd(13), sd(14));
}

double Msckf::LongestImuGapS(Timestamp t) const {
  double longest = 0;
  for (size_t i = 1; i < imu_buffer_.size(); ++i) {
    if (imu_buffer_[i].t <= s_.imu.t) continue;
    longest = std::max(longest, ToSeconds(imu_buffer_[i].t - imu_buffer_[i - 1].t));
    if (imu_buffer_[i].t >= t) break;
  }
  return longest;
}

bool Msckf::Propagate(Timestamp t, Vec3* gyro) {
  // The raw samples, not the interpolated ones: a gap is bridged by interpolation only up to
  // max_imu_gap_s.
  if (LongestImuGapS(t) > options_.max_imu_gap_s) return false;
  const ImuSamples samples = imu::SamplesInInterval(imu_buffer_, s_.imu.t, t);
  if (!samples.empty()) *gyro = samples.back().gyro;
  const ImuState start_fej = s_.imu_fej;
  ImuPropagation pr = PropagateImu(s_.imu, samples, noise_);
  if (msckf_.first_estimate_jacobians) ApplyFirstEstimates(start_fej, pr.state, &pr.Phi);
  const int n = s_.dim(), nc = n - kImuDim;
  MatX& P = s_.P;
  const Mat15 Pii = pr.Phi * P.topLeftCorner<15, 15>() * pr.Phi.transpose() + pr.Q;
  P.topLeftCorner<15, 15>() = 0.5 * (Pii + Pii.transpose());
  if (nc > 0) {
    const MatX Pic = pr.Phi * P.topRightCorner(kImuDim, nc);
    P.topRightCorner(kImuDim, nc) = Pic;
    P.bottomLeftCorner(nc, kImuDim) = Pic.transpose();
  }
  s_.imu = pr.state;
  s_.imu_fej = pr.state;
  return true;
}

bool Msckf::IsStatic(const FeatureFrame& frame) const {
  std::vector<double> d;
  for (const auto& f : frame.features) {
    const auto it = prev_xy_.find(f.id);
    if (it != prev_xy_.end()) d.push_back((f.xy0 - it->second).norm());
  }
  if (d.size() < 10) return false;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  spdlog::trace("msckf: median image motion {:.2f} px", d[d.size() / 2] * options_.focal_px);
  if (d[d.size() / 2] * options_.focal_px >= msckf_.static_parallax_px) return false;
  // A pure rotation about the optical centre also leaves little image motion at long range:
  // the bias-corrected gyro must be quiet too.
  const ImuSamples samples = imu::SamplesInInterval(imu_buffer_, std::max(imu_buffer_.front().t, frame.t - 50'000'000), frame.t);
  Vec3 w = Vec3::Zero();
  for (const auto& m : samples) w += m.gyro;
  if (samples.empty()) return false;
  return (w / samples.size() - s_.imu.bg).norm() < msckf_.static_max_gyro;
}

std::string Msckf::DetectFailure(const Vec3& previous_position, int features_in_frame) {
  const ImuState& x = s_.imu;
  if (!x.p_W.allFinite() || !x.v_W.allFinite() || !x.R_W_B.allFinite() || !s_.P.allFinite())
    return "non-finite state";
  if (x.v_W.norm() > options_.max_speed_mps) return fmt::format("speed {:.1f} m/s", x.v_W.norm());
  if (x.ba.norm() > options_.max_accel_bias) return fmt::format("accel bias {:.2f} m/s^2", x.ba.norm());
  if (x.bg.norm() > options_.max_gyro_bias) return fmt::format("gyro bias {:.2f} rad/s", x.bg.norm());
  if ((x.p_W - previous_position).norm() > options_.max_position_jump_m)
    return fmt::format("position jump {:.2f} m", (x.p_W - previous_position).norm());
  bad_frames_ = features_in_frame < options_.min_features_for_tracking ? bad_frames_ + 1 : 0;
  if (bad_frames_ > options_.max_bad_frames) return fmt::format("{} frames without tracking", bad_frames_);
  return "";
}

void Msckf::Restart(const std::string& reason) {
  spdlog::warn("msckf: reset ({}), re-initializing", reason);
  ++stats_.resets;
  stats_.reset_reasons.push_back(reason);
  for (const auto& c : s_.clones) {
    finished_.push_back({c.t, c.T_W_B});
    if (keyframe_data_) finished_data_.push_back(MakeKeyframeData(c));
  }
  ++segment_;
  init_ = std::make_unique<backend::Estimator>(options_, cameras_, raw_noise_);
  init_->EnableKeyframeData(keyframe_data_);
  init_->EnableStateCovariance(state_covariance_);
  // The initializer needs the recent IMU history (gravity at rest, preintegration).
  init_tracked_frames_ = 0;
  s_ = FilterState();
  tracks_.clear();
}

void Msckf::MarginalizeOldestClones() {
  while (static_cast<int>(s_.clones.size()) > msckf_.max_clones) {
    const Clone& c = s_.clones.front();
    if (IsKeyframe(c)) {
      finished_.push_back({c.t, c.T_W_B});
      ++stats_.keyframes;
      RecordKeyframeTd(c.t);
      if (keyframe_data_) finished_data_.push_back(MakeKeyframeData(c));
      last_keyframe_t_ = c.t;
      last_keyframe_xy_.clear();
      for (const auto& f : clone_features_[c.t]) last_keyframe_xy_[f.id] = f.xy0;
    }
    clone_features_.erase(c.t);
    for (auto& [id, track] : tracks_)
      track.erase(std::remove_if(track.begin(), track.end(), [&](const TrackObservation& o) { return o.t == c.t; }),
                  track.end());
    ReanchorSlamFeatures();
    s_.MarginalizeClone(0);
  }
}

// Every moving frame is a clone; the ones handed on as keyframes (keyframes.tum, loop closure)
// are chosen as the sliding window chooses them: parallax or thin tracking against the last
// keyframe, or max_keyframe_interval_s since it.
bool Msckf::IsKeyframe(const Clone& c) const {
  if (last_keyframe_xy_.empty() || ToSeconds(c.t - last_keyframe_t_) >= options_.max_keyframe_interval_s) return true;
  const auto it = clone_features_.find(c.t);
  if (it == clone_features_.end()) return true;
  std::vector<double> d;
  for (const auto& f : it->second) {
    const auto k = last_keyframe_xy_.find(f.id);
    if (k != last_keyframe_xy_.end()) d.push_back((f.xy0 - k->second).norm());
  }
  if (static_cast<int>(d.size()) < options_.keyframe_min_tracked) return true;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2] * options_.focal_px >= options_.keyframe_parallax_px;
}

KeyframeData Msckf::MakeKeyframeData(const Clone& c) const {
  KeyframeData kd;
  kd.t = c.t;
  kd.t_cam = c.t_cam;
  kd.T_W_B = c.T_W_B;
  kd.segment = segment_;
  const auto it = clone_features_.find(c.t);
  if (it == clone_features_.end()) return kd;
  for (const TrackedFeature& f : it->second) {
    KeyframeFeature kf;
    kf.id = f.id;
    kf.uv0 = f.uv0;
    kf.xy0 = f.xy0;
    const auto p = points_.find(f.id);
    if (p != points_.end()) {
      kf.p_W = p->second;
      kf.has_point = true;
    }
    kd.features.push_back(kf);
  }
  return kd;
}

std::optional<StampedPose> Msckf::LatestPose() const {
  if (init_) return init_->LatestPose();
  return StampedPose{s_.imu.t, SE3(s_.imu.R_W_B, s_.imu.p_W)};
}

std::optional<imu::NavState> Msckf::LatestState() const {
  if (init_) return init_->LatestState();
  return s_.imu.ToNavState();
}

std::vector<StampedPose> Msckf::TakeFinishedKeyframes() {
  std::vector<StampedPose> out;
  out.swap(finished_);
  return out;
}

std::vector<StampedPose> Msckf::WindowKeyframes() const {
  if (init_) return init_->WindowKeyframes();
  std::vector<StampedPose> out;
  for (const auto& c : s_.clones) out.push_back({c.t, c.T_W_B});
  return out;
}

void Msckf::EnableStateCovariance(bool on) {
  state_covariance_ = on;
  if (init_) init_->EnableStateCovariance(on);
}

std::optional<backend::Mat15> Msckf::LatestStateCovariance() const {
  if (!state_covariance_) return std::nullopt;
  if (init_) return init_->LatestStateCovariance();
  // filter_state.h orders the IMU error (dtheta, dp, dv, dbg, dba); state.csv wants (dp, dtheta, ...).
  Eigen::PermutationMatrix<15> to_csv;
  to_csv.indices() << 3, 4, 5, 0, 1, 2, 6, 7, 8, 9, 10, 11, 12, 13, 14;  // old row i -> new row
  const Mat15 P = s_.P.topLeftCorner<kImuDim, kImuDim>();
  return to_csv * P * to_csv.transpose();
}

void Msckf::EnableKeyframeData(bool on) {
  keyframe_data_ = on;
  if (init_) init_->EnableKeyframeData(on);
}

std::vector<KeyframeData> Msckf::TakeFinishedKeyframeData() {
  std::vector<KeyframeData> out;
  out.swap(finished_data_);
  return out;
}

std::vector<KeyframeData> Msckf::WindowKeyframeData() const {
  std::vector<KeyframeData> out;
  if (!keyframe_data_) return out;
  if (init_) {
    out = init_->WindowKeyframeData();
    for (auto& kd : out) kd.segment = segment_;
    return out;
  }
  for (const auto& c : s_.clones) out.push_back(MakeKeyframeData(c));
  return out;
}

}  // namespace dkvins::filter
