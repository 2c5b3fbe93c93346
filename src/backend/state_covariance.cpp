#include "backend/state_covariance.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <ceres/crs_matrix.h>
#include <ceres/problem.h>

#include "backend/estimator.h"
#include "backend/parameter_blocks.h"
#include "core/elapsed.h"

namespace dkvins::backend {

Vec15 StdDevOf(const Mat15& P) {
  Vec15 s;
  for (int i = 0; i < 15; ++i) s(i) = P(i, i) >= 0 ? std::sqrt(P(i, i)) : std::numeric_limits<double>::quiet_NaN();
  return s;
}

namespace {

// J^T J of the variable blocks with the points eliminated: S = Hss - Hsp Hpp^-1 Hps, where Hpp is
// diagonal because each residual row holds at most one point column.
struct ReducedInformation {
  Eigen::MatrixXd S;
  std::unordered_map<const double*, int> offset;  // state block -> first row of S
};

std::optional<ReducedInformation> Reduce(ceres::Problem* problem, const std::vector<double*>& point_blocks) {
  std::vector<double*> all;
  problem->GetParameterBlocks(&all);
  const std::unordered_set<const double*> is_point(point_blocks.begin(), point_blocks.end());
  ReducedInformation out;
  ceres::Problem::EvaluateOptions eo;
  int ns = 0;
  for (double* b : all)
    if (!is_point.count(b) && !problem->IsParameterBlockConstant(b)) {
      out.offset[b] = ns;
      ns += problem->ParameterBlockTangentSize(b);
      eo.parameter_blocks.push_back(b);
    }
  const int np = static_cast<int>(point_blocks.size());
  for (double* b : point_blocks) {
    if (problem->ParameterBlockTangentSize(b) != 1) return std::nullopt;
    eo.parameter_blocks.push_back(b);
  }
  ceres::CRSMatrix J;
  if (!problem->Evaluate(eo, nullptr, nullptr, nullptr, &J)) return std::nullopt;
  Eigen::MatrixXd Hss = Eigen::MatrixXd::Zero(ns, ns), Hsp = Eigen::MatrixXd::Zero(ns, np);
  Eigen::VectorXd hpp = Eigen::VectorXd::Zero(np);
  std::vector<std::pair<int, double>> row;
  for (int r = 0; r < J.num_rows; ++r) {
    row.clear();
    int point = -1;
    double jp = 0;
    for (int k = J.rows[static_cast<size_t>(r)]; k < J.rows[static_cast<size_t>(r) + 1]; ++k) {
      const int c = J.cols[static_cast<size_t>(k)];
      const double v = J.values[static_cast<size_t>(k)];
      if (c < ns) {
        row.emplace_back(c, v);
      } else {
        if (point >= 0) return std::nullopt;  // two points in one row: not block diagonal
        point = c - ns;
        jp = v;
      }
    }
    for (const auto& [ci, vi] : row)
      for (const auto& [cj, vj] : row) Hss(ci, cj) += vi * vj;
    if (point < 0) continue;
    for (const auto& [ci, vi] : row) Hsp(ci, point) += vi * jp;
    hpp(point) += jp * jp;
  }
  // Each point couples only the states of the frames that see it: the update runs over those.
  std::vector<int> nz;
  for (int p = 0; p < np; ++p) {
    if (!(hpp(p) > 1e-12)) continue;  // no information on the point: no coupling either
    nz.clear();
    for (int i = 0; i < ns; ++i)
      if (Hsp(i, p) != 0.0) nz.push_back(i);
    const double w = 1.0 / hpp(p);
    for (const int i : nz)
      for (const int j : nz) Hss(i, j) -= w * Hsp(i, p) * Hsp(j, p);
  }
  out.S = std::move(Hss);
  return out;
}

}  // namespace

std::optional<Mat15> FrameCovariance(ceres::Problem* problem, const double* pose, const double* speed_bias,
                                     const std::vector<double*>& point_blocks) {
  const auto info = Reduce(problem, point_blocks);
  if (!info) return std::nullopt;
  const auto pose_at = info->offset.find(pose);
  if (pose_at == info->offset.end()) return std::nullopt;
  const int n = static_cast<int>(info->S.rows());
  const int m = kPoseTangentSize + (speed_bias ? kSpeedBiasSize : 0);
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, m);  // the frame's columns of the identity
  std::vector<int> rows;
  for (int k = 0; k < kPoseTangentSize; ++k) rows.push_back(pose_at->second + k);
  if (speed_bias) {
    const auto sb_at = info->offset.find(speed_bias);
    if (sb_at == info->offset.end()) return std::nullopt;
    for (int k = 0; k < kSpeedBiasSize; ++k) rows.push_back(sb_at->second + k);
  }
  for (int k = 0; k < m; ++k) E(rows[static_cast<size_t>(k)], k) = 1.0;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(info->S);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0).all()) return std::nullopt;
  const Eigen::MatrixXd X = ldlt.solve(E);
  Mat15 P = Mat15::Constant(std::numeric_limits<double>::quiet_NaN());
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) P(i, j) = 0.5 * (X(rows[static_cast<size_t>(i)], j) + X(rows[static_cast<size_t>(j)], i));
  if (!P.topLeftCorner(m, m).allFinite()) return std::nullopt;
  return P;
}

void Estimator::UpdateNewestCovariance(ceres::Problem* problem, std::vector<double>& depths) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<double*> points;
  points.reserve(depths.size());
  for (double& d : depths) points.push_back(&d);
  FrameState& newest = frames_[count_ - 1];
  newest_covariance_ = FrameCovariance(problem, newest.pose, UsesImu(options_.mode) ? newest.sb : nullptr, points);
  newest_covariance_t_ = newest.t;
  stats_.state_covariance_ms.push_back(MsSince(start));
}

std::optional<Mat15> Estimator::LatestStateCovariance() const {
  if (!initialized() || count_ == 0 || newest_covariance_t_ != frames_[count_ - 1].t) return std::nullopt;
  return newest_covariance_;
}

}  // namespace dkvins::backend
