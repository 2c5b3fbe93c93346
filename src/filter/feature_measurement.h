// MSCKF feature measurement (Mourikis & Roumeliotis 2007, eqs. 20-24): the normalized image
// coordinates of a triangulated point p_W seen from clone i through camera c,
//   p_C = R_C_B (R_W_Bi^T (p_W - p_W_Bi)) + p_C_B,   z = (p_C.x / p_C.z, p_C.y / p_C.z),
// linearized in the clone's error (dtheta_i, dp_i), in p_W and, when camera c's extrinsics are
// states, in their error (T_B_C = (R_B_C Exp(dphi), p_B_C + dp_c): dp_C = [p_C]x dphi - R_C_B dp_c);
// then projected onto the left null
// space of the feature Jacobian so that p_W drops out (Householder QR of H_f).
// With first-estimate Jacobians the Jacobians use the clones' first estimates (and the same p_W
// for H_x and H_f, so that the projection still removes the point), the residual the current ones.
#pragma once
#include <vector>

#include "core/lie.h"
#include "filter/filter_state.h"

namespace dkvins::filter {

struct FeatureObservation {
  int clone = 0;  // index into FilterState::clones
  int cam = 0;    // 0 left, 1 right
  Vec2 xy = Vec2::Zero();
  double dt_row = 0.0;  // rolling shutter: its row's exposure after the clone's time, s (0: global)
};

// With a rolling shutter each observation sees the clone's pose moved over its row time at the
// clone's rates (Clone::PoseAfter); its error is the clone's, rotated: dtheta_row = E^T dtheta
// with E = Exp(w_B dt_row), dp_row = dp (the rates are not states).
// z and its Jacobians for one observation (J_theta, J_p: the clone's error; J_f: p_W; J_ext_theta,
// J_ext_p: the extrinsics' error). False when the point is not in front of the camera.
bool ProjectFeature(const SE3& T_W_B, const SE3& T_B_C, const Vec3& p_W, Vec2* z, Mat23* J_theta = nullptr,
                    Mat23* J_p = nullptr, Mat23* J_f = nullptr, Mat23* J_ext_theta = nullptr,
                    Mat23* J_ext_p = nullptr);

struct FeatureLinearization {
  MatX H_x;  // rows x FilterState::dim()
  MatX H_f;  // rows x 3
  VecX r;    // z - h(x_hat)
};

// Stacks all observations (2 rows each) through the state's extrinsics s.T_B_C (with columns for
// those in the state). False when one projection fails.
bool LinearizeFeature(const FilterState& s, const std::vector<FeatureObservation>& obs, const Vec3& p_W,
                      bool first_estimates, FeatureLinearization* out);

// Replaces H_x, r by their projection onto the left null space of H_f (rows - 3 rows). With
// `seen`: the other 3 rows of Q^T [H_x H_f r] (H_f upper triangular there), the part that
// determines the point (the delayed initialization of a SLAM feature uses it).
void ProjectOutFeature(FeatureLinearization* f, FeatureLinearization* seen = nullptr);

}  // namespace dkvins::filter
