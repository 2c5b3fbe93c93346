// The 7-double pose block shared by every least-squares problem of dkvins (the sliding window,
// the pose graph, the map files): [tx ty tz qx qy qz qw] = T (Eigen quaternion coefficient order).
// Tangent (6): (d_t, d_phi); plus: t + d_t, q * Exp(d_phi) (as SE3::Plus); its Ceres manifold is
// core/pose_manifold.h.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/lie.h"

namespace dkvins {

constexpr int kPoseSize = 7;
constexpr int kPoseTangentSize = 6;

inline SE3 PoseFromBlock(const double* p) {
  return SE3(Eigen::Quaterniond(p[6], p[3], p[4], p[5]), Eigen::Vector3d(p[0], p[1], p[2]));
}

inline void PoseToBlock(const SE3& T, double* p) {
  p[0] = T.t().x();
  p[1] = T.t().y();
  p[2] = T.t().z();
  const Eigen::Quaterniond& q = T.so3();
  p[3] = q.x();
  p[4] = q.y();
  p[5] = q.z();
  p[6] = q.w();
}

}  // namespace dkvins
