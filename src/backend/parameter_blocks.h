// Parameter-block layouts shared by all factors of the back end.
//
//  * Pose block (7 doubles):  [tx ty tz qx qy qz qw]  = T_W_B (Eigen quaternion coeff order).
//    Tangent (6): (d_t, d_phi); plus: t + d_t, q * Exp(d_phi)   (same as SE3::Plus).
//  * SpeedBias block (9):     [v_W (3), gyro bias (3), accel bias (3)].
//  * Inverse depth (1):       rho of a feature in its anchor frame's left camera:
//                             p_C = (x, y, 1) / rho with (x, y) the anchor normalized coords.
//  * Extrinsic block (7):     T_B_C, same layout and manifold as the pose block.
//
// Jacobian convention (as in VINS-Fusion, derived independently): factors fill the
// first 6 columns of each 7-column pose Jacobian with d r / d(tangent) and leave the
// 7th column zero; PoseManifold::PlusJacobian is [I6; 0], so Ceres' chain rule
// J_ambient * PlusJacobian yields exactly d r / d(tangent).
#pragma once
#include "core/pose_block.h"  // the pose and extrinsic blocks' layout and their helpers

namespace dkvins::backend {

constexpr int kSpeedBiasSize = 9;

}  // namespace dkvins::backend
