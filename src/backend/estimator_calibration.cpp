// Estimator: the visual residuals and the online calibration (time offset td and extrinsics,
// issue 18), with the rolling shutter's per-row exposure times. The td and row-time model is in
// reprojection_factors.h (TimedObservation), its pieces in online_calibration.h.
#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "backend/estimator.h"
#include "backend/parameter_blocks.h"
#include "backend/reprojection_factors.h"
#include "imu/imu_interval.h"

namespace dkvins::backend {

Timestamp Estimator::StateTime(Timestamp t_cam) const {
  return td_in_factors_ ? t_cam + FromSeconds(td_[0]) : t_cam;
}

// With td > 0 a frame's state time t + td lies beyond the IMU handed over with it (the sources
// give the samples up to the camera stamp): its interval is first integrated with the newest
// sample held (imu::SamplesInInterval), and re-cut from the real samples here, when the next
// frame brings them. No-op when the interval was complete.
void Estimator::CompleteNewestImu() {
  const int p = count_ - 1;
  if (p < 1 || !frames_[p].pre || frames_[p].imu_end >= frames_[p].t_imu || imu_buffer_.empty() ||
      imu_buffer_.back().t < frames_[p].t_imu)
    return;
  const imu::Preintegration& pre = *frames_[p].pre;
  ImuSamples real;
  for (const ImuSample& m : pre.samples())
    if (m.t <= frames_[p].imu_end) real.push_back(m);
  frames_[p].imu_end = frames_[p].t_imu;  // done (or impossible): never again
  if (real.size() < 2) return;
  const ImuSamples rest = imu::SamplesInInterval(imu_buffer_, real.back().t, frames_[p].t_imu);
  if (rest.size() < 2) return;
  auto full = std::make_shared<imu::Preintegration>(pre.bg_lin(), pre.ba_lin(), imu_noise_, options_.preintegration);
  full->Add(real);
  for (size_t i = 1; i < rest.size(); ++i) full->Add(rest[i]);
  frames_[p].pre = full;
}

Timestamp Estimator::ImuClockStamp(Timestamp t_cam) const {
  for (int i = 0; i < count_; ++i)
    if (frames_[i].t == t_cam) return frames_[i].t_imu;
  return StateTime(t_cam);
}

namespace {

// Slope of the gyro over the samples within +-12 ms of t (least squares; zero without two
// distinct stamps): the angular acceleration, for the rolling shutter's second-order row shift.
Vec3 GyroSlope(const std::vector<const ImuSample*>& samples, Timestamp t) {
  constexpr double kHalfWidthS = 0.012;
  double n = 0, st = 0, stt = 0;
  Vec3 sw = Vec3::Zero(), stw = Vec3::Zero();
  for (const ImuSample* m : samples) {
    const double dt = ToSeconds(m->t - t);
    if (std::abs(dt) > kHalfWidthS) continue;
    n += 1;
    st += dt;
    stt += dt * dt;
    sw += m->gyro;
    stw += dt * m->gyro;
  }
  const double den = n * stt - st * st;
  if (n < 2 || den < 1e-10) return Vec3::Zero();
  return (n * stw - st * sw) / den;
}

}  // namespace

void Estimator::RefreshFrameMotion() {
  // Body motion at each window frame's state time: the gyro and accelerometer sample at the end of
  // the IMU interval ending there (the oldest frame: at the start of the next one), minus the
  // biases, and the gyro's slope over the neighbouring samples of both intervals.
  frame_motion_.assign(count_, std::nullopt);
  if (!ObservationsMove() || !UsesImu(options_.mode)) return;
  for (int i = 0; i < count_; ++i) {
    const ImuSample* s = nullptr;
    if (frames_[i].pre && !frames_[i].pre->samples().empty()) s = &frames_[i].pre->samples().back();
    else if (i + 1 < count_ && frames_[i + 1].pre && !frames_[i + 1].pre->samples().empty())
      s = &frames_[i + 1].pre->samples().front();
    if (!s) continue;
    FrameMotion m;
    m.w_B = s->gyro - Eigen::Map<const Vec3>(frames_[i].sb + 3);
    if (rolling_shutter_) {
      m.f_B = s->accel - Eigen::Map<const Vec3>(frames_[i].sb + 6);
      std::vector<const ImuSample*> near;
      for (int k : {i, i + 1})
        if (k < count_ && frames_[k].pre)
          for (const ImuSample& x : frames_[k].pre->samples()) near.push_back(&x);
      m.dw_B = GyroSlope(near, s->t);
    }
    frame_motion_[i] = m;
  }
}

// The velocity the time offset moves an observation along. Measured velocities (the front-end's
// differences of positions) carry the pixel noise of window observations, and the td fitted with
// them leans on that noise (tests/backend/time_offset_test.cpp measured -20 ms shifts estimated
// near 0 at 0.5 px noise); in IMU modes the velocity is therefore the one the state predicts for
// the point, held fixed within a solve (the factors treat it as a constant):
//     d p_B/dt = -w_B x p_B - v_B,  p_C = T_B_C^-1 p_B,  d xy/dt = (dp_C.xy p_C.z - p_C.xy dp_C.z) / p_C.z^2.
// The front-end's velocity is the fallback (no IMU, no rate, point behind the camera).
Vec2 Estimator::ObservationVelocity(const FeatureObservation& o, bool right, const Vec3& p_W) const {
  const Vec2& measured = right ? o.vel1 : o.vel0;
  const int i = WindowIndex(o.key);
  if (i >= static_cast<int>(frame_motion_.size()) || !frame_motion_[i] || !p_W.allFinite()) return measured;
  const SE3 T_W_B = PoseFromBlock(frames_[i].pose);
  const SE3 T_B_C = PoseFromBlock(ext_[right ? 1 : 0]);
  const Vec3 v_B = T_W_B.R().transpose() * Eigen::Map<const Vec3>(frames_[i].sb);
  const Vec3 p_B = T_W_B.Inverse() * p_W;
  const Vec3 dp_C = T_B_C.R().transpose() * (-frame_motion_[i]->w_B.cross(p_B) - v_B);
  const Vec3 p_C = T_B_C.Inverse() * p_B;
  if (!(p_C.z() > 1e-3)) return measured;
  return (dp_C.head<2>() * p_C.z() - p_C.head<2>() * dp_C.z()) / (p_C.z() * p_C.z());
}

double Estimator::RowTimeOffsetS(const FeatureObservation& o, bool right) const {
  if (!rolling_shutter_) return 0.0;
  return cameras_[std::min<size_t>(right ? 1 : 0, cameras_.size() - 1)].RowTimeOffsetS(right ? o.row1 : o.row0);
}

// Rolling shutter: where the point p_W appeared at the frame's state time t minus where it appears
// at its row's time t + dt, the body moving over dt with the state's velocity and the IMU's rate,
// angular acceleration and acceleration at t (FrameMotion), to second order in dt:
//     R(t + dt) = R Exp(w dt + dw dt^2 / 2),   p(t + dt) = p + v dt + (R f + g) dt^2 / 2.
// Second order because -dt * vel (first order) leaves ~0.1 px at 3 rad/s over half a 14 ms readout
// (the image-plane velocity changes along the projection's curvature, ~2 x w^2 / s^2 at x
// off-centre) and costs accuracy on aggressive motion. Fallback (no IMU sample, point behind a
// camera): -dt * vel with ObservationVelocity.
Vec2 Estimator::RowShift(const FeatureObservation& o, bool right, const Vec3& p_W) const {
  const double dt = RowTimeOffsetS(o, right);
  if (dt == 0.0) return Vec2::Zero();
  const Vec2 linear = -dt * ObservationVelocity(o, right, p_W);
  const int i = WindowIndex(o.key);
  if (i >= static_cast<int>(frame_motion_.size()) || !frame_motion_[i] || !p_W.allFinite()) return linear;
  const FrameMotion& m = *frame_motion_[i];
  const SE3 T_W_B = PoseFromBlock(frames_[i].pose);
  const SE3 T_B_C = PoseFromBlock(ext_[right ? 1 : 0]);
  const Vec3 a_W = T_W_B.R() * m.f_B + GravityW();
  const SE3 T_W_B_row(T_W_B.R() * so3::Exp(m.w_B * dt + 0.5 * dt * dt * m.dw_B),
                      T_W_B.t() + dt * Eigen::Map<const Vec3>(frames_[i].sb) + 0.5 * dt * dt * a_W);
  const Vec3 p_C = (T_W_B * T_B_C).Inverse() * p_W, p_C_row = (T_W_B_row * T_B_C).Inverse() * p_W;
  if (!(p_C.z() > 1e-3 && p_C_row.z() > 1e-3)) return linear;
  return p_C.head<2>() / p_C.z() - p_C_row.head<2>() / p_C_row.z();
}

Vec2 Estimator::CorrectedXy(const FeatureObservation& o, bool right, const Vec3& p_W) const {
  const Vec2& xy = right ? o.xy1 : o.xy0;
  if (!ObservationsMove()) return xy;
  return TimedObservation{xy, ObservationVelocity(o, right, p_W), frames_[WindowIndex(o.key)].td_frame,
                          RowShift(o, right, p_W)}
      .At(td_[0]);
}

bool Estimator::ExtrinsicsExcited() const {
  if (!options_.estimate_extrinsics || !UsesImu(options_.mode) || !initialized()) return false;
  std::vector<Mat3> R;
  for (int i = 0; i < count_; ++i) R.push_back(PoseFromBlock(frames_[i].pose).R());
  return SecondAxisRotationDeg(R) >= options_.extrinsic_min_rotation_deg;
}

bool Estimator::TimeOffsetExcited() const {
  if (!options_.estimate_td || count_ < 2) return false;
  std::vector<double> speed;
  for (const auto& [id, t] : features_.tracks()) {
    const FeatureObservation& o = t.obs.back();
    if (o.key == frames_[count_ - 1].key && o.vel0 != Vec2::Zero()) speed.push_back(o.vel0.norm());
  }
  if (speed.size() < 10) return false;
  std::nth_element(speed.begin(), speed.begin() + speed.size() / 2, speed.end());
  return speed[speed.size() / 2] * options_.focal_px >= options_.td_min_image_speed_px_s;
}

void Estimator::UpdateCalibrationStats() {
  CalibrationStats& c = stats_.calibration;
  c.td_s = td_[0];
  c.T_B_C.clear();
  for (size_t k = 0; k < std::min<size_t>(2, cameras_.size()); ++k) c.T_B_C.push_back(PoseFromBlock(ext_[k]));
  if (!options_.estimate_extrinsics || !UsesImu(options_.mode) || !initialized()) return;
  if (extrinsics_free_) {
    ++c.solves_extrinsics_released;
    c.extrinsics_status = "estimated";
  } else {
    ++c.solves_extrinsics_fixed;
    if (c.solves_extrinsics_released == 0)
      c.extrinsics_status = "not excited: the window never rotated about two axes (fixed at sensor.yaml)";
  }
}

void Estimator::AddVisualResiduals(const std::shared_ptr<const ceres::LossFunction>& loss,
                                   std::vector<Residual>* out) {
  const bool stereo = UsesStereo(options_.mode);
  if (td_prior_) out->push_back({td_prior_, nullptr, {td_}});
  if (extrinsics_free_)
    for (int c = 0; c < (stereo ? 2 : 1); ++c) out->push_back({ext_prior_[c], nullptr, {ext_[c]}});
  RefreshFrameMotion();
  const CameraPoses cams = ObservationsMove() ? CurrentCameraPoses() : CameraPoses();
  Vec3 p_W = Vec3::Zero();
  auto timed = [&](const FeatureObservation& o, bool right) {
    return TimedObservation{right ? o.xy1 : o.xy0, ObservationVelocity(o, right, p_W), frames_[WindowIndex(o.key)].td_frame,
                            RowShift(o, right, p_W)};
  };
  // td fixed in this solve (or not estimated): the observations at the current td, no td block.
  auto xy = [&](const FeatureObservation& o, bool right) { return CorrectedXy(o, right, p_W); };
  // W of the observed end of a factor (observation_whitening.h), at the tracked (uncorrected) xy.
  auto W = [&](const FeatureObservation& o, bool right) { return whitening_.At(right ? 1 : 0, right ? o.xy1 : o.xy0); };
  for (auto& [id, t] : features_.tracks()) {
    if (!t.HasDepth()) continue;
    int n_obs = 0;
    for (const auto& o : t.obs) n_obs += 1 + (stereo && o.has_right);
    if (n_obs < options_.min_observations) continue;
    if (ObservationsMove()) p_W = FeatureManager::PointInWorld(t, cams);
    const FeatureObservation& a = t.obs.front();
    double* pa = frames_[WindowIndex(a.key)].pose;
    if (stereo && a.has_right) {
      if (td_free_)
        out->push_back({std::make_shared<ProjectionOneFrameTwoCamTdFactor>(timed(a, false), timed(a, true), W(a, true)),
                        loss, {ext_[0], ext_[1], &t.inv_depth, td_}});
      else
        out->push_back({std::make_shared<ProjectionOneFrameTwoCamFactor>(xy(a, false), xy(a, true), W(a, true)), loss,
                        {ext_[0], ext_[1], &t.inv_depth}});
    }
    for (size_t j = 1; j < t.obs.size(); ++j) {
      const FeatureObservation& o = t.obs[j];
      double* po = frames_[WindowIndex(o.key)].pose;
      if (td_free_)
        out->push_back({std::make_shared<ProjectionTwoFrameOneCamTdFactor>(timed(a, false), timed(o, false), W(o, false)),
                        loss, {pa, po, ext_[0], &t.inv_depth, td_}});
      else
        out->push_back({std::make_shared<ProjectionTwoFrameOneCamFactor>(xy(a, false), xy(o, false), W(o, false)), loss,
                        {pa, po, ext_[0], &t.inv_depth}});
      if (!(stereo && o.has_right)) continue;
      if (td_free_)
        out->push_back({std::make_shared<ProjectionTwoFrameTwoCamTdFactor>(timed(a, false), timed(o, true), W(o, true)),
                        loss, {pa, po, ext_[0], ext_[1], &t.inv_depth, td_}});
      else
        out->push_back({std::make_shared<ProjectionTwoFrameTwoCamFactor>(xy(a, false), xy(o, true), W(o, true)), loss,
                        {pa, po, ext_[0], ext_[1], &t.inv_depth}});
    }
  }
}

}  // namespace dkvins::backend
