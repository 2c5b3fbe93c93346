// SLAM features of the MSCKF (Geneva et al. 2020, "OpenVINS", sec. on feature representations;
// Li & Mourikis 2013 for the delayed initialization): a feature kept in the state as anchored
// inverse depth (alpha, beta, rho), p_A = (alpha, beta, 1) / rho in camera 0 of its anchor clone,
//   p_W = R_W_Ba (R_B_C0 p_A + p_B_C0) + p_W_Ba.
// Its observations are ordinary EKF measurements (feature_measurement.h's projection, chained
// through p_W); before the anchor clone is marginalized the feature is re-expressed in another
// clone and its covariance transformed by the anchor-change Jacobian.
// Error conventions as filter_state.h: clone and extrinsic rotations perturbed on the right,
// (alpha, beta, rho) additive.
#pragma once
#include <vector>

#include "core/lie.h"
#include "filter/feature_measurement.h"
#include "filter/filter_state.h"

namespace dkvins::filter {

// p_A of (alpha, beta, rho); J: d p_A / d(alpha, beta, rho).
Vec3 AnchoredPoint(const Vec3& abr, Mat3* J = nullptr);
// (x / z, y / z, 1 / z) of a point in front of the camera (z > 0); J: d abr / d p.
Vec3 InverseDepthOf(const Vec3& p, Mat3* J = nullptr);

// Jacobians of the world point of a SLAM feature.
struct SlamPointJacobians {
  Mat3 anchor_theta, anchor_p;  // the anchor clone's error
  Mat3 abr;                     // (alpha, beta, rho)
  Mat3 ext_theta, ext_p;        // camera 0's extrinsics error
};
Vec3 SlamFeatureWorld(const SE3& T_W_Ba, const SE3& T_B_C0, const Vec3& abr, SlamPointJacobians* J = nullptr);

// Re-expressing a feature from anchor a in anchor b (same camera 0):
// abr_b = InverseDepthOf((T_W_Bb T_B_C0)^-1 p_W(a, abr_a)), with its Jacobians.
struct AnchorChange {
  bool ok = false;  // false: the point is not in front of camera 0 of the new anchor
  Vec3 abr = Vec3::Zero();
  Mat3 J_abr = Mat3::Zero();                 // d abr_b / d abr_a
  Eigen::Matrix<double, 3, 6> J_a, J_b, J_ext;  // anchor a's, anchor b's, camera 0's error (dtheta, dp)
};
AnchorChange ChangeAnchorJacobians(const SE3& T_W_Ba, const SE3& T_W_Bb, const SE3& T_B_C0, const Vec3& abr);

// Moves feature j's anchor to clone b: the estimate, its first estimate and the rows/columns of P
// (P_f' = A P with A the anchor-change Jacobian, evaluated at the first estimates when
// first_estimates). hold_extrinsic_translations: camera 0's translation is treated as fixed (no
// columns), as the measurements treat it while it is not excited. False (state untouched) when
// the point is not in front of the new anchor.
bool ChangeAnchor(FilterState* s, int j, int b, bool first_estimates, bool hold_extrinsic_translations = false);

// Observations of feature f (anchored as f says; it need not be in s yet): H_x (rows x s.dim())
// over the observing clones, the anchor clone and the extrinsics in the state; H_f (rows x 3)
// over (alpha, beta, rho); r = z - h(x_hat). With first_estimates the Jacobians use the clones'
// first estimates and f.abr_fej. False when a projection fails.
bool LinearizeSlamFeature(const FilterState& s, const SlamFeature& f, const std::vector<FeatureObservation>& obs,
                          bool first_estimates, FeatureLinearization* out);

}  // namespace dkvins::filter
