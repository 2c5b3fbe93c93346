#include "backend/state_covariance.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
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
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<double*> all;
  problem->GetParameterBlocks(&all);
  std::unordered_map<const double*, int> point_of;
  for (size_t p = 0; p < point_blocks.size(); ++p) {
    if (problem->ParameterBlockTangentSize(point_blocks[p]) != 1) return std::nullopt;
    point_of[point_blocks[p]] = static_cast<int>(p);
  }
  ReducedInformation out;
  int ns = 0;
  for (double* b : all)
    if (!point_of.count(b) && !problem->IsParameterBlockConstant(b)) {
      out.offset[b] = ns;
      ns += problem->ParameterBlockTangentSize(b);
    }
  const int np = static_cast<int>(point_blocks.size());
  Eigen::MatrixXd Hss = Eigen::MatrixXd::Zero(ns, ns), Hsp = Eigen::MatrixXd::Zero(ns, np);
  Eigen::VectorXd hpp = Eigen::VectorXd::Zero(np);
  // Residual block by residual block (Problem::EvaluateResidualBlock applies the loss as the
  // solver does and gives tangent-space Jacobians), without building a whole Jacobian matrix.
  std::vector<ceres::ResidualBlockId> residuals;
  problem->GetResidualBlocks(&residuals);
  std::vector<double*> blocks;
  std::vector<RowMatrix> J;
  std::vector<double*> jptr;
  std::vector<int> off;  // state offset, or -1 - point index, or INT_MIN for constant blocks
  std::vector<double> r;
  for (const ceres::ResidualBlockId id : residuals) {
    blocks.clear();
    problem->GetParameterBlocksForResidualBlock(id, &blocks);
    const int nr = problem->GetCostFunctionForResidualBlock(id)->num_residuals();
    const size_t nb = blocks.size();
    J.resize(std::max(J.size(), nb));
    jptr.assign(nb, nullptr);
    off.assign(nb, std::numeric_limits<int>::min());
    int points_here = 0;
    for (size_t k = 0; k < nb; ++k) {
      if (const auto s = out.offset.find(blocks[k]); s != out.offset.end()) off[k] = s->second;
      else if (const auto p = point_of.find(blocks[k]); p != point_of.end()) off[k] = -1 - p->second, ++points_here;
      else continue;  // constant: no Jacobian asked (Ceres refuses one)
      J[k].resize(nr, problem->ParameterBlockTangentSize(blocks[k]));
      jptr[k] = J[k].data();
    }
    if (points_here > 1) return std::nullopt;  // two points in one residual: not block diagonal
    r.resize(static_cast<size_t>(nr));
    double cost = 0;
    if (!problem->EvaluateResidualBlock(id, true, &cost, r.data(), jptr.data())) return std::nullopt;
    for (size_t a = 0; a < nb; ++a) {
      if (!jptr[a]) continue;
      for (size_t c = 0; c < nb; ++c) {
        if (!jptr[c] || (off[a] < 0 && off[c] < 0)) continue;
        if (off[a] >= 0 && off[c] >= 0)
          Hss.block(off[a], off[c], J[a].cols(), J[c].cols()).noalias() += J[a].transpose() * J[c];
        else if (off[a] >= 0)
          Hsp.block(off[a], -1 - off[c], J[a].cols(), 1).noalias() += J[a].transpose() * J[c];
      }
      if (off[a] < 0) hpp(-1 - off[a]) += J[a].squaredNorm();
    }
  }
  // Each point couples only the states of the frames that see it: the update runs over those.
  std::vector<int> nz;
  std::vector<double> v;
  for (int p = 0; p < np; ++p) {
    if (!(hpp(p) > 1e-12)) continue;  // no information on the point: no coupling either
    nz.clear();
    v.clear();
    const double* col = Hsp.col(p).data();
    for (int i = 0; i < ns; ++i)
      if (col[i] != 0.0) nz.push_back(i), v.push_back(col[i]);
    const double w = 1.0 / hpp(p);
    for (size_t b = 0; b < nz.size(); ++b) {  // column by column (Hss is column major)
      double* dst = Hss.col(nz[b]).data();
      const double wb = w * v[b];
      for (size_t a = 0; a < nz.size(); ++a) dst[nz[a]] -= wb * v[a];
    }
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
