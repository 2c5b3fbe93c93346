// Pose graph: a drifting simulated chain closed by one loop edge gets corrected.
#include <gtest/gtest.h>

#include <random>

#include "../backend/factor_jacobian_check.h"
#include "core/pose_block.h"
#include "loop/pose_graph.h"
#include "loop/pose_graph_factors.h"

namespace dkvins::loop {
namespace {

Mat3 Rpy(double roll, double pitch, double yaw) {
  return RotZ(yaw) * Eigen::AngleAxisd(pitch, Vec3::UnitY()).toRotationMatrix() *
         Eigen::AngleAxisd(roll, Vec3::UnitX()).toRotationMatrix();
}

// Ground truth: a circle of radius 3 m with small roll/pitch; odometry: the same relative
// motions with a yaw error and a scale-free translation error per step (drift in x, y, z, yaw).
struct Chain {
  std::vector<SE3> gt, odom;
};

Chain MakeChain(int n, double yaw_drift_per_step, const Vec3& t_drift_per_step) {
  Chain c;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    c.gt.emplace_back(Rpy(0.05 * std::sin(3 * a), 0.04 * std::cos(2 * a), a + M_PI / 2),
                      Vec3(3 * std::cos(a), 3 * std::sin(a), 1.0 + 0.2 * std::sin(a)));
  }
  c.odom.push_back(c.gt[0]);
  for (int i = 1; i < n; ++i) {
    const SE3 rel = c.gt[i - 1].Inverse() * c.gt[i];
    // Drift in the 4 unobservable directions: a yaw and translation error in the world.
    SE3 next = c.odom.back() * rel;
    const Mat3 Rd = RotZ(yaw_drift_per_step);
    next = SE3(Mat3(Rd * next.R()), Vec3(next.t() + t_drift_per_step));
    // Keep the true roll/pitch (observable from gravity): only yaw and position drift.
    const double yaw = YawOf(next.R());
    const Mat3 Rgt_rp = RotZ(YawOf(c.gt[i].R())).transpose() * c.gt[i].R();
    c.odom.emplace_back(Mat3(RotZ(yaw) * Rgt_rp), next.t());
  }
  return c;
}

// Sequential and loop edges equally weighted (the expectations below assume it).
PoseGraphOptions EqualWeights() {
  PoseGraphOptions o;
  o.sigma_t_m = o.loop_sigma_t_m;
  o.sigma_rot_rad = o.loop_sigma_rot_rad;
  return o;
}

// The chain's bodies rotated by a fixed mounting R_B_B' (same positions, same world-frame drift).
Chain Mounted(const Chain& c, const Mat3& R_mount) {
  Chain m;
  for (const auto& T : c.gt) m.gt.emplace_back(Mat3(T.R() * R_mount), T.t());
  for (const auto& T : c.odom) m.odom.emplace_back(Mat3(T.R() * R_mount), T.t());
  return m;
}

void CheckFourDofCorrectsDriftingChain(const Chain& c) {
  const int n = static_cast<int>(c.gt.size());
  PoseGraph g(EqualWeights());
  for (int i = 0; i < n; ++i) g.AddNode(i, c.odom[i], c.odom[i], true);
  g.SetFixed(0);
  const double end_error_before = (c.odom.back().t() - c.gt.back().t()).norm();
  ASSERT_GT(end_error_before, 0.5);
  // Loop: the last keyframe sees the first one; the measured rotation has a 0.2 deg tilt error
  // (about a horizontal axis), as PnP would give.
  const SE3 T_loop = c.gt[0].Inverse() * c.gt[n - 1];
  const Vec3 tilt_axis_B = c.gt[n - 1].R().transpose() * Vec3(1, 1, 0).normalized();
  g.AddLoopEdge(0, n - 1, SE3(Mat3(T_loop.R() * so3::Exp(Vec3(0.0035 * tilt_axis_B))), T_loop.t()));
  ASSERT_TRUE(g.Optimize());
  const double end_error_after = (g.pose(n - 1).t() - c.gt.back().t()).norm();
  // World-frame yaw between the optimized and the true last pose (tilts are equal).
  const double yaw_error_after = std::abs(ZAngle(g.pose(n - 1).R() * c.gt.back().R().transpose()));
  std::cout << "4-DoF end error " << end_error_before << " -> " << end_error_after << " m\n";
  EXPECT_LT(end_error_after, 0.02 * end_error_before);
  // Loop edge and the n-1 sequential edges have equal weight: the loop keeps ~1/n of the yaw drift.
  const double yaw_drift = 0.004 * (n - 1);
  EXPECT_LT(yaw_error_after, 2.0 * yaw_drift / n);
  double max_mid = 0;
  for (int i = 0; i < n; ++i) {
    // Roll/pitch untouched: gravity in the body frame (the tilt R^T e_z) equals the odometry's,
    // and the rotation changed by a world z-rotation only.
    EXPECT_LT((c.odom[i].R().transpose() * Vec3::UnitZ() - g.pose(i).R().transpose() * Vec3::UnitZ()).norm(), 1e-9)
        << "node " << i;
    max_mid = std::max(max_mid, (g.pose(i).t() - c.gt[i].t()).norm());
  }
  // Drift accumulates linearly: spread over the loop, the worst node is well below the end error.
  EXPECT_LT(max_mid, 0.1 * end_error_before);
  // Gauge: the first keyframe did not move.
  EXPECT_LT((g.pose(0).t() - c.odom[0].t()).norm(), 1e-12);
  EXPECT_LT((g.pose(0).R() - c.odom[0].R()).norm(), 1e-12);
}

TEST(PoseGraph, FourDofLoopEdgeCorrectsDriftingChain) {
  CheckFourDofCorrectsDriftingChain(MakeChain(60, 0.004, Vec3(0.01, -0.006, 0.003)));
}

// EuRoC's IMU has its x axis pointing up: the ZYX yaw of such a body pose is singular, and a
// small tilt error of a loop measurement became a large yaw error (a graph parametrized by it
// turned a 0.3 deg drift into a 3.5 deg correction on the simulated loop); the yaw correction
// about the world z axis works for any mounting.
TEST(PoseGraph, FourDofCorrectsDriftingChainOfBodiesWithVerticalXAxis) {
  const Mat3 x_up = Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitY()).toRotationMatrix();
  ASSERT_NEAR((x_up * Vec3::UnitX()).z(), 1.0, 1e-12);
  CheckFourDofCorrectsDriftingChain(Mounted(MakeChain(60, 0.004, Vec3(0.01, -0.006, 0.003)), x_up));
}

TEST(PoseGraph, FourDofOutlierLoopEdgeIsDownweighted) {
  const int n = 40;
  const Chain c = MakeChain(n, 0.003, Vec3(0.008, 0.0, 0.0));
  PoseGraph g;
  for (int i = 0; i < n; ++i) g.AddNode(i, c.odom[i], c.odom[i], true);
  g.SetFixed(0);
  g.AddLoopEdge(0, n - 1, c.gt[0].Inverse() * c.gt[n - 1]);
  g.AddLoopEdge(1, n - 2, c.gt[1].Inverse() * c.gt[n - 2]);
  // A wrong loop (2 m off) must not drag the solution far (Huber loss).
  g.AddLoopEdge(n / 2, n - 3, SE3(Quat::Identity(), Vec3(2.0, 0, 0)) * (c.gt[n / 2].Inverse() * c.gt[n - 3]));
  ASSERT_TRUE(g.Optimize());
  EXPECT_EQ(g.num_loop_edges(), 3);
  EXPECT_LT((g.pose(n - 1).t() - c.gt.back().t()).norm(), 0.3);
}

TEST(PoseGraph, SixDofJacobiansMatchNumeric) {
  std::mt19937 rng(3);
  std::normal_distribution<double> nd;
  for (int k = 0; k < 5; ++k) {
    auto rnd = [&] {
      return SE3(so3::ExpQuat(Vec3(nd(rng), nd(rng), nd(rng))), Vec3(nd(rng), nd(rng), nd(rng)));
    };
    const SE3 Ti = rnd(), Tj = rnd(), meas = (Ti.Inverse() * Tj) * SE3::Exp((Vec6() << 0.1, -0.1, 0.05, 0.1, 0.2, -0.1).finished());
    SixDofEdgeCost cost(meas, 0.1, 0.02);
    std::vector<double> a(7), b(7);
    PoseToBlock(Ti, a.data());
    PoseToBlock(Tj, b.data());
    backend::test::ExpectJacobiansMatchNumeric(cost, {a, b}, 1e-5);
  }
}

TEST(PoseGraph, SixDofLoopEdgeCorrectsDriftingChain) {
  const int n = 50;
  const Chain c = MakeChain(n, 0.004, Vec3(0.01, -0.006, 0.003));
  PoseGraphOptions o = EqualWeights();
  o.mode = PoseGraphMode::k6Dof;
  PoseGraph g(o);
  for (int i = 0; i < n; ++i) g.AddNode(i, c.odom[i], c.odom[i], true);
  g.SetFixed(0);
  const double before = (c.odom.back().t() - c.gt.back().t()).norm();
  g.AddLoopEdge(0, n - 1, c.gt[0].Inverse() * c.gt[n - 1]);
  ASSERT_TRUE(g.Optimize());
  const double after = (g.pose(n - 1).t() - c.gt.back().t()).norm();
  std::cout << "6-DoF end error " << before << " -> " << after << " m\n";
  EXPECT_LT(after, 0.1 * before);
  EXPECT_LT((g.pose(0).t() - c.odom[0].t()).norm(), 1e-12);
}

}  // namespace
}  // namespace dkvins::loop
