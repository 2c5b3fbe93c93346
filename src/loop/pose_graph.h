// Pose graph over keyframes for loop correction.
//
// 4-DoF (default, visual-inertial): each keyframe has a position and a yaw correction psi
// about the world z axis, R = R_z(psi) B with B its rotation before the optimization; roll and
// pitch (the tilt R^T e_z) stay at the odometry's values because gravity makes them observable
// (VINS-Mono, Qin et al. 2018, Sec. VIII-B; formulation derived here independently). Edge
// residual, with (t_ij, R_ij) the measured relative motion, dp = B_i t_ij and dyaw the z-angle
// of B_i R_ij B_j^T:
//     r_t   = R_z(psi_i)^T (p_j - p_i) - dp
//     r_yaw = wrap(psi_j - psi_i - dyaw)
// The yaw is a left correction rather than the ZYX yaw of the body pose, which is singular for
// bodies whose x axis is vertical (EuRoC's IMU).
// This is invariant to a global translation + yaw, the unobservable directions of VIO.
// 6-DoF (stereo-only): residual [R_i^T (p_j - p_i) - dt ; Log(dR^T R_i^T R_j)] on the
// project's pose manifold (analytic Jacobians, see pose_graph_factors.h).
// Sequential edges connect consecutive nodes of a segment; loop edges carry a robust loss.
#pragma once
#include <vector>

#include "core/lie.h"
#include "core/time.h"

namespace dkvins::loop {

enum class PoseGraphMode { k4Dof, k6Dof };

struct PoseGraphOptions {
  PoseGraphMode mode = PoseGraphMode::k4Dof;
  double sigma_t_m = 0.01;          // relative translation std of a sequential edge
  double sigma_rot_rad = 0.002;     // relative yaw / rotation std of a sequential edge
  double loop_sigma_t_m = 0.05;     // same for loop edges
  double loop_sigma_rot_rad = 0.01;
  double loop_huber = 1.0;          // Huber threshold on the whitened loop residual
  int max_iterations = 50;
};

// Yaw of the ZYX Euler decomposition R = Rz(yaw) Ry(pitch) Rx(roll) (singular when the body x
// axis is vertical, as EuRoC's IMU x axis is: not used for body poses by the graph).
double YawOf(const Mat3& R);
// Angle of the z-rotation closest to M (well defined for a rotation near a z-rotation, e.g. a
// world-frame correction or a relative rotation between nodes of the same tilt).
double ZAngle(const Mat3& M);
Mat3 RotZ(double yaw);
double WrapAngle(double a);  // to (-pi, pi]

struct PoseGraphEdge {
  int i = 0, j = 0;
  SE3 T_i_j;          // measured pose of node j in node i's body frame
  bool loop = false;
};

class PoseGraph {
 public:
  explicit PoseGraph(const PoseGraphOptions& options = {}) : options_(options) {}

  // Adds a node with its odometry pose; its initial estimate is `T_W_B_init` (e.g. the
  // odometry pose moved by the current drift correction). With `link_previous` a
  // sequential edge from the previous node (measured by the odometry) is added.
  int AddNode(Timestamp t, const SE3& T_W_B_odom, const SE3& T_W_B_init, bool link_previous);
  void AddLoopEdge(int i, int j, const SE3& T_i_j);
  // Fixed nodes are not optimized (the gauge: first keyframe, or a loaded map).
  void SetFixed(int i, bool fixed = true) { nodes_.at(i).fixed = fixed; }

  // Optimizes all nodes; returns false if Ceres reported failure (estimates unchanged).
  bool Optimize();

  int size() const { return static_cast<int>(nodes_.size()); }
  Timestamp time(int i) const { return nodes_.at(i).t; }
  const SE3& odometry(int i) const { return nodes_.at(i).T_odom; }
  SE3 pose(int i) const { return nodes_.at(i).estimate; }
  void SetPose(int i, const SE3& T) { nodes_.at(i).estimate = T; }
  bool fixed(int i) const { return nodes_.at(i).fixed; }
  const std::vector<PoseGraphEdge>& edges() const { return edges_; }
  const PoseGraphOptions& options() const { return options_; }
  int num_loop_edges() const;
  void AddEdge(const PoseGraphEdge& e) { edges_.push_back(e); }  // for map loading

 private:
  struct Node {
    Timestamp t = 0;
    SE3 T_odom, estimate;
    bool fixed = false;
  };
  bool Optimize4Dof();
  bool Optimize6Dof();

  PoseGraphOptions options_;
  std::vector<Node> nodes_;
  std::vector<PoseGraphEdge> edges_;
};

}  // namespace dkvins::loop
