// Trajectory alignment on associated positions: Umeyama SE(3)/Sim(3), position+yaw (4-DoF).
#pragma once
#include <string>
#include <vector>

#include "core/lie.h"
#include "core/trajectory.h"

namespace dkvins::eval {

enum class Alignment { kNone, kSE3, kSim3, kPosYaw };

std::string ToString(Alignment a);           // "none", "se3", "sim3", "posyaw"
Alignment ParseAlignment(const std::string& s);  // throws ConfigError on an unknown name

// Maps estimate coordinates onto the ground truth: p_gt ~= T * (scale * p_est).
// Applied to a pose as in evo: the position is scaled, then the pose is left-multiplied by T
// (R' = R_T R, p' = R_T (s p) + t_T).
struct AlignResult {
  SE3 T;
  double scale = 1.0;
};

// Umeyama (IEEE PAMI 1991, eq. 38-42): least-squares R, t (and c when with_scale) minimizing
// sum |dst_i - (c R src_i + t)|^2. Throws DataError for fewer than 3 points or, with scale, a
// degenerate (single-point) source.
AlignResult Umeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, bool with_scale);

// 4-DoF alignment for VIO (gravity makes roll/pitch observable): rotation about z and a
// translation minimizing sum |dst_i - (Rz(yaw) src_i + t)|^2, closed form
// yaw = atan2(sum(x'_x y'_y - x'_y y'_x), sum(x'_x y'_x + x'_y y'_y)) on centered points.
// Throws DataError for fewer than 2 points.
AlignResult AlignPositionYaw(const std::vector<Vec3>& src, const std::vector<Vec3>& dst);

// Aligns associated (equally long) trajectories by their positions; kNone gives the identity.
AlignResult Align(const Trajectory& est, const Trajectory& gt, Alignment method);

StampedPose ApplyAlignment(const AlignResult& a, const StampedPose& p);
Trajectory ApplyAlignment(const AlignResult& a, const Trajectory& traj);

}  // namespace dkvins::eval
