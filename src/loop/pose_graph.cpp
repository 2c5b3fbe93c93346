#include "loop/pose_graph.h"

#include <ceres/ceres.h>

#include "core/pose_block.h"
#include "core/pose_manifold.h"
#include "core/log.h"
#include "loop/pose_graph_factors.h"

namespace dkvins::loop {

double YawOf(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }

Mat3 RotZ(double yaw) { return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(); }

double WrapAngle(double a) { return WrapAngleT(a); }

bool SixDofEdgeCost::Evaluate(double const* const* params, double* residuals, double** jacobians) const {
  const SE3 Ti = PoseFromBlock(params[0]), Tj = PoseFromBlock(params[1]);
  const Mat3 Ri = Ti.R(), Rj = Tj.R();
  const Vec3 d = Ri.transpose() * (Tj.t() - Ti.t());
  const Vec3 et = d - T_ij_.t();
  const Vec3 er = so3::Log(Mat3(T_ij_.R().transpose() * Ri.transpose() * Rj));
  Eigen::Map<Vec6> r(residuals);
  r.head<3>() = wt_ * et;
  r.tail<3>() = wr_ * er;
  if (!jacobians) return true;
  const Mat3 JrInv = so3::RightJacobianInverse(er);
  if (jacobians[0]) {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.block<3, 3>(0, 0) = -wt_ * Ri.transpose();
    J.block<3, 3>(0, 3) = wt_ * Hat(d);
    J.block<3, 3>(3, 3) = -wr_ * JrInv * Rj.transpose() * Ri;
  }
  if (jacobians[1]) {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[1]);
    J.setZero();
    J.block<3, 3>(0, 0) = wt_ * Ri.transpose();
    J.block<3, 3>(3, 3) = wr_ * JrInv;
  }
  return true;
}

int PoseGraph::AddNode(Timestamp t, const SE3& T_W_B_odom, const SE3& T_W_B_init, bool link_previous) {
  const int id = size();
  if (link_previous && id > 0) {
    PoseGraphEdge e;
    e.i = id - 1;
    e.j = id;
    e.T_i_j = nodes_.back().T_odom.Inverse() * T_W_B_odom;
    edges_.push_back(e);
  }
  nodes_.push_back({t, T_W_B_odom, T_W_B_init, false});
  return id;
}

void PoseGraph::AddLoopEdge(int i, int j, const SE3& T_i_j) {
  PoseGraphEdge e;
  e.i = i;
  e.j = j;
  e.T_i_j = T_i_j;
  e.loop = true;
  edges_.push_back(e);
}

int PoseGraph::num_loop_edges() const {
  int n = 0;
  for (const auto& e : edges_) n += e.loop;
  return n;
}

bool PoseGraph::Optimize() {
  if (nodes_.empty()) return true;
  return options_.mode == PoseGraphMode::k4Dof ? Optimize4Dof() : Optimize6Dof();
}

namespace {
// Sparse Cholesky, one thread, silent; false (with a warning) when Ceres fails.
bool SolveGraph(int max_iterations, ceres::Problem* problem) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem, &summary);
  if (summary.termination_type == ceres::FAILURE) {
    spdlog::warn("pose graph: optimization failed: {}", summary.message);
    return false;
  }
  return true;
}
}  // namespace

double ZAngle(const Mat3& M) { return std::atan2(M(1, 0) - M(0, 1), M(0, 0) + M(1, 1)); }

bool PoseGraph::Optimize4Dof() {
  // Parameters: each node's position and a yaw *correction* psi about the world z axis on the
  // left of its current rotation B (R = Rz(psi) B, psi starts at 0). Left z-rotations leave the
  // tilt R^T e_z untouched, so roll/pitch stay the odometry's for any body axes. (A ZYX yaw of
  // the body pose would not do: EuRoC's IMU x axis points up, where that yaw is singular.)
  const int n = size();
  std::vector<double> p(3 * n), yaw(n, 0.0);
  std::vector<Mat3> B(n);
  for (int i = 0; i < n; ++i) {
    const SE3& T = nodes_[i].estimate;
    Eigen::Map<Vec3>{&p[3 * i]} = T.t();
    B[i] = T.R();
  }
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  YawManifold yaw_manifold;
  for (const auto& e : edges_) {
    // The measurement in terms of the corrections: R_i^T (p_j - p_i) = t_ij with R_i = Rz(psi_i) B_i
    // gives Rz(psi_i)^T (p_j - p_i) = B_i t_ij; R_j = R_i R_ij gives Rz(psi_j - psi_i) = B_i R_ij B_j^T,
    // of which the z-angle is taken (the rest is the tilt disagreement, not a 4-DoF residual).
    const Vec3 dp = B[e.i] * e.T_i_j.t();
    const double dyaw = ZAngle(B[e.i] * e.T_i_j.R() * B[e.j].transpose());
    const double st = e.loop ? options_.loop_sigma_t_m : options_.sigma_t_m;
    const double sr = e.loop ? options_.loop_sigma_rot_rad : options_.sigma_rot_rad;
    auto* cost = new ceres::AutoDiffCostFunction<FourDofEdgeCost, 4, 3, 1, 3, 1>(new FourDofEdgeCost(dp, dyaw, st, sr));
    ceres::LossFunction* loss = e.loop ? new ceres::HuberLoss(options_.loop_huber) : nullptr;
    problem.AddResidualBlock(cost, loss, &p[3 * e.i], &yaw[e.i], &p[3 * e.j], &yaw[e.j]);
  }
  for (int i = 0; i < n; ++i) {
    if (!problem.HasParameterBlock(&yaw[i])) continue;
    problem.SetManifold(&yaw[i], &yaw_manifold);
    if (nodes_[i].fixed) {
      problem.SetParameterBlockConstant(&p[3 * i]);
      problem.SetParameterBlockConstant(&yaw[i]);
    }
  }
  if (!SolveGraph(options_.max_iterations, &problem)) return false;
  for (int i = 0; i < n; ++i)
    if (!nodes_[i].fixed) nodes_[i].estimate = SE3(Mat3(RotZ(yaw[i]) * B[i]), Vec3(Eigen::Map<Vec3>(&p[3 * i])));
  return true;
}

bool PoseGraph::Optimize6Dof() {
  const int n = size();
  std::vector<double> x(7 * n);
  for (int i = 0; i < n; ++i) PoseToBlock(nodes_[i].estimate, &x[7 * i]);
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  PoseManifold manifold;
  for (const auto& e : edges_) {
    const double st = e.loop ? options_.loop_sigma_t_m : options_.sigma_t_m;
    const double sr = e.loop ? options_.loop_sigma_rot_rad : options_.sigma_rot_rad;
    ceres::LossFunction* loss = e.loop ? new ceres::HuberLoss(options_.loop_huber) : nullptr;
    problem.AddResidualBlock(new SixDofEdgeCost(e.T_i_j, st, sr), loss, &x[7 * e.i], &x[7 * e.j]);
  }
  for (int i = 0; i < n; ++i) {
    if (!problem.HasParameterBlock(&x[7 * i])) continue;
    problem.SetManifold(&x[7 * i], &manifold);
    if (nodes_[i].fixed) problem.SetParameterBlockConstant(&x[7 * i]);
  }
  if (!SolveGraph(options_.max_iterations, &problem)) return false;
  for (int i = 0; i < n; ++i)
    if (!nodes_[i].fixed) nodes_[i].estimate = PoseFromBlock(&x[7 * i]);
  return true;
}

}  // namespace dkvins::loop
