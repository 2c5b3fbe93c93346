// Pose graph: a drifting simulated chain closed by one loop edge gets corrected.
#include <gtest/gtest.h>

#include <random>

#include "../backend/factor_jacobian_check.h"
#include "backend/parameter_blocks.h"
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

TEST(PoseGraph, FourDofLoopEdgeCorrectsDriftingChain) {
  const int n = 60;
  const Chain c = MakeChain(n, 0.004, Vec3(0.01, -0.006, 0.003));
  PoseGraph g(EqualWeights());
  for (int i = 0; i < n; ++i) g.AddNode(i, c.odom[i], c.odom[i], true);
  g.SetFixed(0);
  const double end_error_before = (c.odom.back().t() - c.gt.back().t()).norm();
  ASSERT_GT(end_error_before, 0.5);
  // Loop: the last keyframe sees the first one (true relative pose, as PnP would measure).
  g.AddLoopEdge(0, n - 1, c.gt[0].Inverse() * c.gt[n - 1]);
  ASSERT_TRUE(g.Optimize());
  const double end_error_after = (g.pose(n - 1).t() - c.gt.back().t()).norm();
  const double yaw_error_after = std::abs(WrapAngle(YawOf(g.pose(n - 1).R()) - YawOf(c.gt.back().R())));
  std::cout << "4-DoF end error " << end_error_before << " -> " << end_error_after << " m\n";
  EXPECT_LT(end_error_after, 0.02 * end_error_before);
  // Loop edge and the n-1 sequential edges have equal weight: the loop keeps ~1/n of the yaw drift.
  const double yaw_drift = 0.004 * (n - 1);
  EXPECT_LT(yaw_error_after, 2.0 * yaw_drift / n);
  double max_mid = 0;
  for (int i = 0; i < n; ++i) {
    // Roll/pitch untouched: the non-yaw part of the rotation equals the odometry's.
    const Mat3 rp_odom = RotZ(YawOf(c.odom[i].R())).transpose() * c.odom[i].R();
    const Mat3 rp_opt = RotZ(YawOf(g.pose(i).R())).transpose() * g.pose(i).R();
    EXPECT_LT((rp_odom - rp_opt).norm(), 1e-9) << "node " << i;
    max_mid = std::max(max_mid, (g.pose(i).t() - c.gt[i].t()).norm());
  }
  // Drift accumulates linearly: spread over the loop, the worst node is well below the end error.
  EXPECT_LT(max_mid, 0.1 * end_error_before);
  // Gauge: the first keyframe did not move.
  EXPECT_LT((g.pose(0).t() - c.odom[0].t()).norm(), 1e-12);
  EXPECT_LT((g.pose(0).so3().coeffs() - c.odom[0].so3().coeffs()).norm(), 1e-12);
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
    backend::PoseToBlock(Ti, a.data());
    backend::PoseToBlock(Tj, b.data());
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
