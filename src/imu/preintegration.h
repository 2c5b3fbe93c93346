// On-manifold IMU preintegration between two keyframes i and j
// (Forster et al., "On-Manifold Preintegration", TRO 2017; Qin et al., VINS-Mono, TRO 2018),
// with midpoint integration of the raw samples.
//
// Preintegrated terms, expressed in body frame i (g = world gravity, T = t_j - t_i):
//   dR = R_i^T R_j
//   dv = R_i^T (v_j - v_i - g T)
//   dp = R_i^T (p_j - p_i - v_i T - 1/2 g T^2)
// Midpoint step k -> k+1 (h = t_{k+1} - t_k, hat a = a - ba, hat w = w - bg):
//   w = 1/2 (w_k + w_{k+1}) - bg;            dR_{k+1} = dR_k Exp(w h)
//   a = 1/2 (dR_k hat a_k + dR_{k+1} hat a_{k+1})
//   dp_{k+1} = dp_k + dv_k h + 1/2 a h^2;    dv_{k+1} = dv_k + a h
//
// Error state (15), also the residual order of the IMU factor:
//   [dp (0..2), dphi (3..5), dv (6..8), dbg (9..11), dba (12..14)], rotation perturbed on the
//   right: dR_true = dR Exp(dphi).
// Noise (continuous densities sigma from ImuNoise): over one step of length h the mean of the
// measurement white noise has covariance sigma^2 / h (so a simulator adding per-sample noise
// with std sigma * sqrt(rate) matches), the bias random walk adds sigma_rw^2 * h.
// Bias Jacobians: d(dp, dphi, dv) / d(bg, ba) at the linearization bias, for the first-order
// correction dR(bg) ~= dR Exp(J_R_bg (bg - bg_lin)), dv(b) ~= dv + J_v_bg dbg + J_v_ba dba, ...
#pragma once
#include <Eigen/Core>
#include <string>

#include "core/diagnostics.h"
#include "core/measurements.h"
#include "core/time.h"
#include "core/types.h"
#include "imu/nav_state.h"
#include "imu/preintegration_options.h"

namespace dkvins::imu {

using Vec15 = Eigen::Matrix<double, 15, 1>;
using Mat15 = Eigen::Matrix<double, 15, 15>;
using Mat15x6 = Eigen::Matrix<double, 15, 6>;

// Offsets into the 15-dimensional error state / residual.
constexpr int kIdxP = 0;
constexpr int kIdxR = 3;
constexpr int kIdxV = 6;
constexpr int kIdxBg = 9;
constexpr int kIdxBa = 12;

// The preintegrated terms after a first-order bias correction.
struct PreintegratedDeltas {
  Vec3 dp = Vec3::Zero();
  Vec3 dv = Vec3::Zero();
  Quat dq = Quat::Identity();
};

class Preintegration {
 public:
  // bg, ba: linearization biases (the current estimate at keyframe i).
  // Throws ConfigError when noise or options fail their Check().
  Preintegration(const Vec3& bg, const Vec3& ba, const ImuNoise& noise,
                 const ImuPreintegrationOptions& options = {});

  // Appends one sample (time order). The first sample only sets t0. A sample with a
  // non-finite or implausibly large value, a duplicate timestamp or an earlier timestamp is
  // skipped (counted, logged, and recorded in diagnostics() as a warning).
  void Add(const ImuSample& s);
  void Add(const ImuSamples& samples);

  // Re-integrates all stored samples with new linearization biases.
  void Repropagate(const Vec3& bg, const Vec3& ba);
  // True if (bg, ba) is further from the linearization biases than the option thresholds.
  bool NeedsRepropagation(const Vec3& bg, const Vec3& ba) const;

  // Terms corrected to first order for biases (bg, ba).
  PreintegratedDeltas Corrected(const Vec3& bg, const Vec3& ba) const;
  // Propagates state i to time t1 with the bias-corrected terms (biases of i kept).
  NavState Predict(const NavState& i, const Vec3& gravity_W = GravityW()) const;
  // Unwhitened residual [r_p, r_q, r_v, r_bg, r_ba] between states i and j:
  //   r_p = R_i^T (p_j - p_i - v_i T - g T^2 / 2) - dp(b_i)
  //   r_q = Log(dR(bg_i)^T R_i^T R_j)
  //   r_v = R_i^T (v_j - v_i - g T) - dv(b_i)
  //   r_bg = bg_j - bg_i,  r_ba = ba_j - ba_i
  Vec15 Evaluate(const NavState& i, const NavState& j, const Vec3& gravity_W = GravityW()) const;

  // Accessors.
  Timestamp t0() const { return t0_; }
  Timestamp t1() const { return t1_; }
  double dt() const { return dt_; }  // seconds, sum of integrated steps
  const Vec3& delta_p() const { return dp_; }
  const Vec3& delta_v() const { return dv_; }
  const Quat& delta_q() const { return dq_; }
  const Vec3& bg_lin() const { return bg_; }
  const Vec3& ba_lin() const { return ba_; }
  const Mat15& covariance() const { return cov_; }
  // S with S^T S = covariance^-1 (S = L^-1 for covariance = L L^T); updated on every Add /
  // Repropagate, so reading it is thread-safe while the object is not modified.
  const Mat15& sqrt_information() const { return sqrt_info_; }
  // Columns (bg, ba) of d(error state at j) / d(biases at i); rows as the error state.
  const Mat15x6& bias_jacobian() const { return jac_; }
  Mat3 J_p_bg() const { return jac_.block<3, 3>(kIdxP, 0); }
  Mat3 J_p_ba() const { return jac_.block<3, 3>(kIdxP, 3); }
  Mat3 J_R_bg() const { return jac_.block<3, 3>(kIdxR, 0); }
  Mat3 J_v_bg() const { return jac_.block<3, 3>(kIdxV, 0); }
  Mat3 J_v_ba() const { return jac_.block<3, 3>(kIdxV, 3); }
  const ImuSamples& samples() const { return samples_; }  // accepted raw samples
  int num_skipped() const { return num_skipped_; }
  const Diagnostics& diagnostics() const { return diag_; }
  const ImuNoise& noise() const { return noise_; }
  const ImuPreintegrationOptions& options() const { return options_; }

 private:
  void ResetIntegration();
  void Integrate(const ImuSample& a, const ImuSample& b);
  void UpdateSqrtInformation();
  void Skip(const ImuSample& s, const std::string& why);

  ImuNoise noise_;
  ImuPreintegrationOptions options_;
  Vec3 bg_, ba_;

  ImuSamples samples_;
  Timestamp t0_ = 0, t1_ = 0;
  double dt_ = 0.0;
  Vec3 dp_ = Vec3::Zero(), dv_ = Vec3::Zero();
  Quat dq_ = Quat::Identity();
  Mat15 cov_ = Mat15::Zero();
  Mat15 sqrt_info_ = Mat15::Identity();
  Mat15x6 jac_ = Mat15x6::Zero();

  int num_skipped_ = 0;
  Diagnostics diag_;
};

}  // namespace dkvins::imu
