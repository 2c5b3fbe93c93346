#include "imu/preintegration.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "core/error.h"
#include "core/lie.h"
#include "imu/imu_interval.h"

namespace dkvins::imu {
namespace {
constexpr const char* kSource = "imu preintegration";
}  // namespace

Preintegration::Preintegration(const Vec3& bg, const Vec3& ba, const ImuNoise& noise,
                               const ImuPreintegrationOptions& options)
    : noise_(noise), options_(options), bg_(bg), ba_(ba) {
  std::string err = noise.Check();
  if (!err.empty()) throw ConfigError("imu noise: " + err);
  err = options.Check();
  if (!err.empty()) throw ConfigError("imu preintegration options: " + err);
  if (!bg.allFinite() || !ba.allFinite()) throw Error("Preintegration: non-finite linearization bias");
  ResetIntegration();
}

void Preintegration::ResetIntegration() {
  dt_ = 0.0;
  dp_.setZero();
  dv_.setZero();
  dq_.setIdentity();
  cov_.setZero();
  jac_.setZero();
  jac_.block<3, 3>(kIdxBg, 0).setIdentity();
  jac_.block<3, 3>(kIdxBa, 3).setIdentity();
  UpdateSqrtInformation();
}

void Preintegration::Skip(const ImuSample& s, const std::string& why) {
  ++num_skipped_;
  const std::string msg = "skipped IMU sample at t=" + std::to_string(s.t) + " ns: " + why;
  diag_.Warn(kSource, 0, msg);
}

void Preintegration::Add(const ImuSamples& samples) {
  for (const ImuSample& s : samples) Add(s);
}

void Preintegration::Add(const ImuSample& s) {
  if (!IsFinite(s)) return Skip(s, "non-finite value");
  if (s.gyro.norm() > options_.max_gyro_norm || s.accel.norm() > options_.max_accel_norm)
    return Skip(s, "implausibly large value");
  if (samples_.empty()) {
    samples_.push_back(s);
    t0_ = t1_ = s.t;
    return;
  }
  const ImuSample& prev = samples_.back();
  if (s.t == prev.t) {
    // Exact duplicates are expected where an interpolated end meets a real sample: silent.
    if (s.gyro != prev.gyro || s.accel != prev.accel) Skip(s, "duplicate timestamp with different values");
    return;
  }
  if (s.t < prev.t) return Skip(s, "timestamp before the previous sample");
  const double h = ToSeconds(s.t - prev.t);
  if (h > options_.max_sample_gap_s) {
    const std::string msg = "gap of " + std::to_string(h) + " s between IMU samples before t=" +
                            std::to_string(s.t) + " ns";
      diag_.Warn(kSource, 0, msg);
  }
  Integrate(prev, s);
  samples_.push_back(s);
  t1_ = s.t;
  UpdateSqrtInformation();
}

// One midpoint step with the linearized error-state recursion
//   x_{k+1} = F x_k + G n,   n = [eta_g, eta_a, w_bg, w_ba]  (measurement noise, bias walk).
// Derivation (perturbing the input biases bg -> bg + dbg etc., rotation error on the right):
//   dphi_{k+1} = E^T dphi_k - Jr(w h) h (dbg - eta_g),           E = Exp(w h)
//   a' = dR_k Exp(dphi_k) (hat a_k - dba + eta_a) and the same at k+1, so
//   d a = A_phi dphi_k + A_bg dbg + A_ba dba + (noise terms) with
//     A_phi = -1/2 (dR_k [hat a_k]x + dR_{k+1} [hat a_{k+1}]x E^T)
//     A_bg  =  1/2 dR_{k+1} [hat a_{k+1}]x Jr h
//     A_ba  = -1/2 (dR_k + dR_{k+1})
//   dv_{k+1} = dv_k + d a h,   dp_{k+1} = dp_k + dv_k h + 1/2 d a h^2.
void Preintegration::Integrate(const ImuSample& a, const ImuSample& b) {
  const double h = ToSeconds(b.t - a.t);
  const Vec3 w = 0.5 * (a.gyro + b.gyro) - bg_;
  const Vec3 wh = w * h;
  const Quat q_step = so3::ExpQuat(wh);
  const Quat q1 = (dq_ * q_step).normalized();
  const Mat3 Rk = dq_.toRotationMatrix();
  const Mat3 Rk1 = q1.toRotationMatrix();
  const Mat3 Et = q_step.toRotationMatrix().transpose();
  const Mat3 Jr = so3::RightJacobian(wh);
  const Vec3 ak = a.accel - ba_;
  const Vec3 ak1 = b.accel - ba_;
  const Vec3 acc = 0.5 * (Rk * ak + Rk1 * ak1);

  const Mat3 A_phi = -0.5 * (Rk * Hat(ak) + Rk1 * Hat(ak1) * Et);
  const Mat3 A_bg = 0.5 * Rk1 * Hat(ak1) * Jr * h;
  const Mat3 A_ba = -0.5 * (Rk + Rk1);
  const Mat3 I = Mat3::Identity();
  const double h2 = 0.5 * h * h;

  Mat15 F = Mat15::Identity();
  F.block<3, 3>(kIdxP, kIdxR) = A_phi * h2;
  F.block<3, 3>(kIdxP, kIdxV) = I * h;
  F.block<3, 3>(kIdxP, kIdxBg) = A_bg * h2;
  F.block<3, 3>(kIdxP, kIdxBa) = A_ba * h2;
  F.block<3, 3>(kIdxR, kIdxR) = Et;
  F.block<3, 3>(kIdxR, kIdxBg) = -Jr * h;
  F.block<3, 3>(kIdxV, kIdxR) = A_phi * h;
  F.block<3, 3>(kIdxV, kIdxBg) = A_bg * h;
  F.block<3, 3>(kIdxV, kIdxBa) = A_ba * h;

  // Noise enters like a negative bias perturbation: eta_g ~ -dbg, eta_a ~ -dba.
  Eigen::Matrix<double, 15, 12> G = Eigen::Matrix<double, 15, 12>::Zero();
  G.block<3, 3>(kIdxP, 0) = -A_bg * h2;
  G.block<3, 3>(kIdxP, 3) = -A_ba * h2;
  G.block<3, 3>(kIdxR, 0) = Jr * h;
  G.block<3, 3>(kIdxV, 0) = -A_bg * h;
  G.block<3, 3>(kIdxV, 3) = -A_ba * h;
  G.block<3, 3>(kIdxBg, 6) = I;
  G.block<3, 3>(kIdxBa, 9) = I;

  Eigen::Matrix<double, 12, 1> q;
  q.segment<3>(0).setConstant(noise_.gyro_noise_density * noise_.gyro_noise_density / h);
  q.segment<3>(3).setConstant(noise_.accel_noise_density * noise_.accel_noise_density / h);
  q.segment<3>(6).setConstant(noise_.gyro_random_walk * noise_.gyro_random_walk * h);
  q.segment<3>(9).setConstant(noise_.accel_random_walk * noise_.accel_random_walk * h);

  cov_ = F * cov_ * F.transpose() + G * q.asDiagonal() * G.transpose();
  cov_ = 0.5 * (cov_ + cov_.transpose());
  jac_ = F * jac_;

  dp_ += dv_ * h + acc * h2;
  dv_ += acc * h;
  dq_ = q1;
  dt_ += h;
}

void Preintegration::UpdateSqrtInformation() {
  // covariance = L L^T  =>  covariance^-1 = L^-T L^-1, S = L^-1. A zero-length interval has a
  // singular covariance: a tiny diagonal floor keeps S finite (the residual is then ~0 anyway).
  Mat15 P = cov_;
  const double floor = 1e-24 + 1e-12 * P.diagonal().cwiseAbs().maxCoeff();
  Eigen::LLT<Mat15> llt(P);
  if (llt.info() != Eigen::Success || (llt.matrixL().toDenseMatrix().diagonal().array() <= 0.0).any()) {
    P.diagonal().array() += floor;
    llt.compute(P);
  }
  sqrt_info_ = llt.matrixL().solve(Mat15::Identity());
}

void Preintegration::Repropagate(const Vec3& bg, const Vec3& ba) {
  if (!bg.allFinite() || !ba.allFinite()) throw Error("Preintegration::Repropagate: non-finite bias");
  bg_ = bg;
  ba_ = ba;
  ResetIntegration();
  for (size_t k = 1; k < samples_.size(); ++k) Integrate(samples_[k - 1], samples_[k]);
  UpdateSqrtInformation();
}

bool Preintegration::NeedsRepropagation(const Vec3& bg, const Vec3& ba) const {
  return (bg - bg_).norm() > options_.repropagate_gyro_bias_threshold ||
         (ba - ba_).norm() > options_.repropagate_accel_bias_threshold;
}

PreintegratedDeltas Preintegration::Corrected(const Vec3& bg, const Vec3& ba) const {
  const Vec3 dbg = bg - bg_;
  const Vec3 dba = ba - ba_;
  PreintegratedDeltas d;
  d.dp = dp_ + J_p_bg() * dbg + J_p_ba() * dba;
  d.dv = dv_ + J_v_bg() * dbg + J_v_ba() * dba;
  d.dq = (dq_ * so3::ExpQuat(J_R_bg() * dbg)).normalized();
  return d;
}

NavState Preintegration::Predict(const NavState& i, const Vec3& g) const {
  const PreintegratedDeltas d = Corrected(i.bg, i.ba);
  const double T = dt_;
  const Quat& q_i = i.T_W_B.so3();
  NavState j = i;
  j.T_W_B = SE3(q_i * d.dq, i.T_W_B.t() + i.v_W * T + 0.5 * g * T * T + q_i * d.dp);
  j.v_W = i.v_W + g * T + q_i * d.dv;
  return j;
}

Vec15 Preintegration::Evaluate(const NavState& i, const NavState& j, const Vec3& g) const {
  const PreintegratedDeltas d = Corrected(i.bg, i.ba);
  const double T = dt_;
  const Quat qi_inv = i.T_W_B.so3().conjugate();
  Vec15 r;
  r.segment<3>(kIdxP) = qi_inv * (j.T_W_B.t() - i.T_W_B.t() - i.v_W * T - 0.5 * g * T * T) - d.dp;
  r.segment<3>(kIdxR) = so3::Log(Quat(d.dq.conjugate() * qi_inv * j.T_W_B.so3()));
  r.segment<3>(kIdxV) = qi_inv * (j.v_W - i.v_W - g * T) - d.dv;
  r.segment<3>(kIdxBg) = j.bg - i.bg;
  r.segment<3>(kIdxBa) = j.ba - i.ba;
  return r;
}

}  // namespace dkvins::imu
