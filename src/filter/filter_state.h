// State of the MSCKF filter (Mourikis & Roumeliotis 2007; layout after Geneva et al. 2020).
//
// Conventions: Hamilton quaternions (Eigen), rotations R_W_B (body to world). The error state is
// the manifold "minus" of backend/lie.h: rotation perturbed on the right (in the body frame),
// everything else additive:
//   R = R_hat Exp(dtheta),  p = p_hat + dp,  v = v_hat + dv,  bg = bg_hat + dbg,  ba = ba_hat + dba.
// Error-state layout (order of P's rows/columns):
//   [0,3) dtheta  [3,6) dp_W  [6,9) dv_W  [9,12) dbg  [12,15) dba   -- the IMU at the newest time
//   then the calibration states (each only while estimated, Geneva et al. 2020):
//   TdIndex(): dtd (s), the camera-IMU time offset, t_imu = t_cam + td;
//   ExtrinsicIndex(c) + [0,3) dtheta, + [3,6) dp of camera c's T_B_C = (R_B_C Exp(dtheta), p_B_C + dp)
//   SlamIndex(j) + [0,3) d(alpha, beta, rho) of SLAM feature j (anchored inverse depth, below)
//   CloneIndex(i) + [0,3) dtheta_i, + [3,6) dp_i                    -- clone i (IMU pose at its time)
// The clones stay last, so that a new clone is appended; SLAM features sit before them.
// Clones are kept oldest first. A clone is the IMU pose at the true time of its image,
// t_cam + td: with td in the state it is cloned at t_cam + td_hat and correlated with td through
// d(clone)/d(td) = (w_B, v_W) (Li & Mourikis 2014, "Online temporal calibration for camera-IMU
// systems"), so the feature measurements need no td column of their own.
#pragma once
#include <deque>
#include <vector>

#include <Eigen/Core>

#include "core/feature_frame.h"
#include "core/lie.h"
#include "core/time.h"
#include "core/types.h"
#include "imu/nav_state.h"

namespace dkvins::filter {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;
using Mat15 = Eigen::Matrix<double, 15, 15>;

constexpr int kImuDim = 15;
constexpr int kCloneDim = 6;
constexpr int kSlamDim = 3;
constexpr int kTheta = 0, kPos = 3, kVel = 6, kBg = 9, kBa = 12;

struct ImuState {
  Timestamp t = 0;
  Mat3 R_W_B = Mat3::Identity();
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec3 bg = Vec3::Zero();
  Vec3 ba = Vec3::Zero();

  imu::NavState ToNavState() const;
  static ImuState FromNavState(Timestamp t, const imu::NavState& s);
  // Applies a 15-vector error (layout above).
  ImuState Plus(const Eigen::Matrix<double, 15, 1>& d) const;
};

struct Clone {
  Timestamp t = 0;      // IMU clock: t_cam + td_hat when it was taken
  Timestamp t_cam = 0;  // camera stamp of its image
  SE3 T_W_B;       // current estimate
  SE3 T_W_B_fej;   // first estimate (the value when the clone was taken)
  // Body rates at t (gyro minus bias, velocity), held constant over a rolling-shutter readout:
  // the pose when row time dt (s, CameraCalibration::RowTimeOffsetS) after t was exposed.
  Vec3 w_B = Vec3::Zero(), v_W = Vec3::Zero();
  SE3 PoseAfter(const SE3& T, double dt) const {
    return dt == 0.0 ? T : SE3(T.so3() * so3::ExpQuat(Vec3(w_B * dt)), T.t() + v_W * dt);
  }
};

// A SLAM feature: a long track kept in the state (Geneva et al. 2020, anchored inverse depth):
// p_A = (alpha, beta, 1) / rho in camera 0 of its anchor clone, p_W = T_W_B_anchor T_B_C0 p_A
// (slam_feature.h). The anchor moves to another clone before its own is marginalized.
struct SlamFeature {
  FeatureId id = 0;
  int anchor = 0;                 // index into FilterState::clones
  Vec3 abr = Vec3(0, 0, 1);       // (alpha, beta, rho), current estimate
  Vec3 abr_fej = Vec3(0, 0, 1);   // first estimate, in the same anchor (re-expressed when it moves)
};

struct FilterState {
  ImuState imu;
  ImuState imu_fej;  // FEJ of the IMU at imu.t: its value before the latest update
  double td = 0.0;            // camera-IMU time offset (s): a state when td_in_state, else fixed
  bool td_in_state = false;
  std::vector<SE3> T_B_C;     // every camera's extrinsics: states for the first extrinsics_in_state
  int extrinsics_in_state = 0;
  std::vector<SlamFeature> slam;
  std::deque<Clone> clones;
  MatX P;            // covariance of the error state, dim() square

  int CalibrationDim() const { return (td_in_state ? 1 : 0) + kCloneDim * extrinsics_in_state; }
  int SlamDim() const { return kSlamDim * static_cast<int>(slam.size()); }
  int dim() const { return kImuDim + CalibrationDim() + SlamDim() + kCloneDim * static_cast<int>(clones.size()); }
  int TdIndex() const { return kImuDim; }
  int ExtrinsicIndex(int cam) const { return kImuDim + (td_in_state ? 1 : 0) + kCloneDim * cam; }
  int SlamIndex(int j) const { return kImuDim + CalibrationDim() + kSlamDim * j; }
  int CloneIndex(int i) const { return kImuDim + CalibrationDim() + SlamDim() + kCloneDim * i; }
  // Adds the IMU pose as a new (newest) clone: P grows by the copied rows/columns. dclone_dtd:
  // d(clone error)/d(td) = (w_B, v_W) at the clone (CloneTimeJacobian), used when td_in_state.
  void AugmentClone(Timestamp t_cam = 0, const Vec6& dclone_dtd = Vec6::Zero());
  // Removes clone i and its rows/columns from P. No SLAM feature may be anchored in it
  // (ChangeAnchor first); later anchors shift down.
  void MarginalizeClone(int i);
  // Appends SLAM features (k of them) after the existing ones: P_fx (3k x dim()) their
  // cross-covariance with the current state, P_ff (3k x 3k) their covariance.
  void AddSlamFeatures(const std::vector<SlamFeature>& f, const MatX& P_fx, const MatX& P_ff);
  // Removes SLAM feature j and its rows/columns from P.
  void RemoveSlamFeature(int j);
  // Applies an error vector of size dim() to the IMU, calibration, SLAM features and clones.
  void ApplyCorrection(const VecX& dx);
};

}  // namespace dkvins::filter
