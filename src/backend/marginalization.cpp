#include "backend/marginalization.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "backend/parameter_blocks.h"
#include "core/pose_manifold.h"
#include "backend/robust_correction.h"
#include "backend/window_linearization.h"
#include "core/error.h"
#include "core/lie.h"

namespace dkvins::backend {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

bool IsPoseBlock(int size) { return size == kPoseSize; }
int TangentSizeOf(int size) { return IsPoseBlock(size) ? kPoseTangentSize : size; }

// Symmetric pseudo-inverse with eigenvalues <= eps treated as zero.
Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& A, double eps) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (A + A.transpose()));
  const Eigen::VectorXd l = es.eigenvalues();
  Eigen::VectorXd inv(l.size());
  for (int i = 0; i < l.size(); ++i) inv(i) = l(i) > eps ? 1.0 / l(i) : 0.0;
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

// True if the Cholesky factorization succeeded with every pivot^2 above eps (the same bound
// below which the eigen-decomposition path treats an eigenvalue as zero).
bool WellConditioned(const Eigen::LLT<Eigen::MatrixXd>& llt, double eps) {
  if (llt.info() != Eigen::Success) return false;
  const Eigen::VectorXd d = llt.matrixLLT().diagonal();
  return d.allFinite() && (d.array() * d.array()).minCoeff() > eps;
}

// The loss folded in (robust_correction.h); J[0..nb) and r corrected in place.
void ApplyLoss(const ceres::LossFunction& loss, Eigen::VectorXd& r, std::vector<RowMatrix>& J, size_t nb) {
  const LossCorrection c = CorrectionFor(loss, r.squaredNorm());
  for (size_t k = 0; k < nb; ++k) CorrectJacobian(c, r, J[k]);
  CorrectResidual(c, r);
}

// The Schur complement of the first m (dropped) tangent dimensions of H, b: H* and b* of the k
// kept ones. H_mm positive definite (the usual case): Cholesky solves; rank-deficient: its
// pseudo-inverse.
void SchurComplementOfDropped(const Eigen::MatrixXd& H, const Eigen::VectorXd& b, int m, int k, double eps,
                              Eigen::MatrixXd* Hs, Eigen::VectorXd* bs) {
  if (m == 0) {
    *Hs = H;
    *bs = b;
    return;
  }
  const Eigen::MatrixXd Hmm = H.topLeftCorner(m, m);
  Eigen::LLT<Eigen::MatrixXd> llt(Hmm);
  if (WellConditioned(llt, eps)) {
    const Eigen::MatrixXd X = llt.solve(H.topRightCorner(m, k));  // H_mm^-1 H_mk
    *Hs = H.bottomRightCorner(k, k) - H.bottomLeftCorner(k, m) * X;
    *bs = b.tail(k) - X.transpose() * b.head(m);
  } else {
    const Eigen::MatrixXd Hkm_Hmm_inv = H.bottomLeftCorner(k, m) * PseudoInverse(Hmm, eps);
    *Hs = H.bottomRightCorner(k, k) - Hkm_Hmm_inv * H.topRightCorner(m, k);
    *bs = b.tail(k) - Hkm_Hmm_inv * b.head(m);
  }
}

// The prior's residual form of H*, b*: J_p^T J_p = H*, J_p^T r_p = -b*.
struct PriorFactor {
  Eigen::MatrixXd J, information;
  Eigen::VectorXd r;
  int rank = 0;
};

PriorFactor FactorPrior(const Eigen::MatrixXd& Hs, const Eigen::VectorXd& bs, double eps) {
  const int k = static_cast<int>(Hs.rows());
  const Eigen::MatrixXd Hsym = 0.5 * (Hs + Hs.transpose());
  PriorFactor f;
  // Full rank: H* = L L^T  ->  J_p = L^T, r_p = -L^-1 b*.
  Eigen::LLT<Eigen::MatrixXd> llt(Hsym);
  if (WellConditioned(llt, eps)) {
    const Eigen::MatrixXd L = llt.matrixL();
    f.J = L.transpose();
    f.r = -L.triangularView<Eigen::Lower>().solve(bs);
    f.rank = k;
    f.information = Hsym;  // = J_p^T J_p up to rounding, without the k^3 product
    return f;
  }
  // Rank-deficient: H* = V diag(l) V^T  ->  J_p = diag(sqrt(l)) V^T,  r_p = -diag(1/sqrt(l)) V^T b*.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hsym);
  const Eigen::VectorXd l = es.eigenvalues();
  Eigen::VectorXd sqrt_l(k), inv_sqrt_l(k);
  for (int i = 0; i < k; ++i) {
    const bool keep = l(i) > eps;
    f.rank += keep ? 1 : 0;
    sqrt_l(i) = keep ? std::sqrt(l(i)) : 0.0;
    inv_sqrt_l(i) = keep ? 1.0 / std::sqrt(l(i)) : 0.0;
  }
  const Eigen::MatrixXd Vt = es.eigenvectors().transpose();
  f.J = sqrt_l.asDiagonal() * Vt;
  f.r = -(inv_sqrt_l.asDiagonal() * (Vt * bs));
  f.information = f.J.transpose() * f.J;
  return f;
}


}  // namespace

// ---------------------------------------------------------------- MarginalizationPrior

void MarginalizationPrior::Remap(const std::unordered_map<const double*, double*>& old_to_new) {
  std::vector<double*> remapped;
  remapped.reserve(blocks_.size());
  std::unordered_set<const double*> seen;
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const auto it = old_to_new.find(blocks_[k]);
    if (it == old_to_new.end())
      throw Error(fmt::format("marginalization prior: kept block {} (address {}, size {}) is missing from the "
                              "address map; map it to itself to keep it",
                              k, static_cast<const void*>(blocks_[k]), sizes_[k]));
    if (!it->second) throw Error(fmt::format("marginalization prior: kept block {} is mapped to null", k));
    if (!seen.insert(it->second).second)
      throw Error(fmt::format("marginalization prior: two kept blocks are mapped to the same address {}",
                              static_cast<const void*>(it->second)));
    remapped.push_back(it->second);
  }
  blocks_ = std::move(remapped);
}

Eigen::VectorXd MarginalizationPrior::TangentDelta(double const* const* values) const {
  Eigen::VectorXd dx(tangent_dim_);
  for (size_t k = 0; k < blocks_.size(); ++k) {
    const int off = tangent_offsets_[k];
    if (IsPoseBlock(sizes_[k])) {
      dx.segment<6>(off) = PoseFromBlock(values[k]).Minus(PoseFromBlock(x0_[k].data()));
    } else {
      dx.segment(off, sizes_[k]) = Eigen::Map<const Eigen::VectorXd>(values[k], sizes_[k]) - x0_[k];
    }
  }
  return dx;
}

// ---------------------------------------------------------------- MarginalizationInfo

void MarginalizationInfo::AddResidualBlock(std::shared_ptr<const ceres::CostFunction> cost,
                                           std::shared_ptr<const ceres::LossFunction> loss,
                                           std::vector<double*> blocks, const std::vector<int>& drop_indices) {
  if (!cost) throw Error("marginalization: residual block without a cost function");
  const std::vector<int32_t>& sizes = cost->parameter_block_sizes();
  if (sizes.size() != blocks.size())
    throw Error(fmt::format("marginalization: cost function has {} parameter blocks but {} were given",
                            sizes.size(), blocks.size()));
  for (size_t k = 0; k < blocks.size(); ++k) {
    if (!blocks[k]) throw Error(fmt::format("marginalization: parameter block {} is null", k));
    const auto it = size_of_.find(blocks[k]);
    if (it != size_of_.end() && it->second != sizes[k])
      throw Error(fmt::format("marginalization: block {} used with size {} and earlier with size {}",
                              static_cast<const void*>(blocks[k]), sizes[k], it->second));
  }
  for (int d : drop_indices)
    if (d < 0 || d >= static_cast<int>(blocks.size()))
      throw Error(fmt::format("marginalization: drop index {} out of range [0, {})", d, blocks.size()));
  for (size_t k = 0; k < blocks.size(); ++k) {
    if (size_of_.try_emplace(blocks[k], sizes[k]).second) order_.push_back(blocks[k]);  // no node unless new
  }
  for (int d : drop_indices) dropped_.insert(blocks[d]);
  residuals_.push_back({std::move(cost), std::move(loss), std::move(blocks)});
}

struct MarginalizationInfo::Reduced {
  Eigen::MatrixXd H;  // full symmetric
  Eigen::VectorXd b;
  int m = 0;          // leading dropped dimensions
};

bool MarginalizationInfo::FitsWindowSolver() const {
  auto dropped_scalar = [&](const double* b) { return dropped_.count(b) && size_of_.at(b) == 1; };
  for (const double* b : order_)
    if (!dropped_scalar(b) && !constant_.count(b) && TangentSizeOf(size_of_.at(b)) > linearization::kMaxTangent)
      return false;
  for (const ResidualTerm& res : residuals_) {
    const int scalars = static_cast<int>(std::count_if(res.blocks.begin(), res.blocks.end(), dropped_scalar));
    const bool prior = !res.loss && dynamic_cast<const MarginalizationFactor*>(res.cost.get());
    if (scalars > 1 || (scalars > 0 && prior)) return false;
  }
  return true;
}

MarginalizationInfo::Reduced MarginalizationInfo::LinearizeWithWindowSolver(double eps) const {
  // States: the dropped blocks that are not scalars, then the kept ones (both by first appearance,
  // the prior's order); the dropped scalars are the solver's eliminated blocks.
  std::vector<SolverState> states;
  Reduced out;
  for (const bool dropped : {true, false})
    for (double* b : order_) {
      const int size = size_of_.at(b);
      if (dropped_.count(b) != static_cast<size_t>(dropped) || (dropped && size == 1) || constant_.count(b)) continue;
      states.push_back({b, size, IsPoseBlock(size), false});
      if (dropped) out.m += TangentSizeOf(size);
    }
  for (double* b : order_)
    if (constant_.count(b)) states.push_back({b, size_of_.at(b), IsPoseBlock(size_of_.at(b)), true});
  const linearization::Layout layout = linearization::MakeLayout(states, residuals_);
  linearization::System sys;
  const int failed = linearization::Linearize(layout, residuals_, &sys);
  if (failed >= 0)
    throw Error(fmt::format("marginalization: residual block {} failed to evaluate or is not finite", failed));
  std::vector<double> inv;
  linearization::ReduceSystem(layout, sys, 0.0, eps, &out.H, &out.b, &inv);  // b = -g reduced
  return out;
}

MarginalizationInfo::Reduced MarginalizationInfo::LinearizeDense(const std::unordered_map<const double*, int>& offset,
                                                                 int dropped_scalars, int n, double eps) const {
  // Accumulate H = J^T J and b = -J^T r over all residual blocks (tangent space). Only the upper
  // triangle's blocks are formed (mirrored below afterwards), with the Jacobian buffers reused.
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  bool scalars_independent = true;  // no residual couples two dropped scalars: their H block is diagonal
  const PoseManifold pose_manifold;
  Eigen::VectorXd r;
  std::vector<RowMatrix> J;
  std::vector<Eigen::MatrixXd> Jt;  // tangent-space Jacobians
  std::vector<double*> jptr;
  std::vector<int> off;
  for (size_t ri = 0; ri < residuals_.size(); ++ri) {
    const ResidualTerm& res = residuals_[ri];
    const int nr = res.cost->num_residuals();
    const size_t nb = res.blocks.size();
    r.resize(nr);
    if (J.size() < nb) J.resize(nb), Jt.resize(nb), jptr.resize(nb), off.resize(nb);
    int scalars_here = 0;
    for (size_t j = 0; j < nb; ++j) {
      const auto at = offset.find(res.blocks[j]);
      off[j] = at == offset.end() ? -1 : at->second;  // -1: a constant block
      J[j].setZero(nr, off[j] < 0 ? 0 : size_of_.at(res.blocks[j]));
      jptr[j] = off[j] < 0 ? nullptr : J[j].data();
      scalars_here += off[j] >= 0 && off[j] < dropped_scalars;
    }
    if (scalars_here > 1) scalars_independent = false;
    if (!res.cost->Evaluate(res.blocks.data(), r.data(), jptr.data()))
      throw Error(fmt::format("marginalization: residual block {} failed to evaluate", ri));
    bool finite = r.allFinite();
    for (size_t j = 0; j < nb; ++j) finite = finite && J[j].allFinite();
    if (!finite) throw Error(fmt::format("marginalization: residual block {} is not finite", ri));
    if (res.loss) ApplyLoss(*res.loss, r, J, nb);
    for (size_t j = 0; j < nb; ++j) {
      if (off[j] < 0) continue;
      if (IsPoseBlock(static_cast<int>(J[j].cols()))) {
        Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
        pose_manifold.PlusJacobian(res.blocks[j], P.data());
        Jt[j].noalias() = J[j] * P;
      } else {
        Jt[j] = J[j];
      }
    }
    for (size_t a = 0; a < nb; ++a) {
      if (off[a] < 0) continue;
      const int ta = static_cast<int>(Jt[a].cols());
      for (size_t c = 0; c < nb; ++c) {
        if (off[c] < off[a]) continue;  // lower triangle: mirrored at the end; constants (-1) skipped
        H.block(off[a], off[c], ta, Jt[c].cols()).noalias() += Jt[a].transpose() * Jt[c];
      }
      b.segment(off[a], ta).noalias() -= Jt[a].transpose() * r;
    }
  }
  H.triangularView<Eigen::StrictlyLower>() = H.transpose();
  Reduced out;
  out.m = 0;
  for (double* blk : order_)
    if (dropped_.count(blk)) out.m += TangentSizeOf(size_of_.at(blk));
  // Independent dropped scalars (the inverse depths anchored in the dropped frame) have a diagonal
  // H block: eliminate them one by one (a rank update) before the dense Schur complement of the
  // rest, instead of factorizing them with it. Exact; eigenvalues <= eps count as zero as below.
  if (dropped_scalars > 0 && scalars_independent) {
    const int s = dropped_scalars, rest = n - s;
    Eigen::VectorXd inv(s);
    for (int i = 0; i < s; ++i) inv(i) = H(i, i) > eps ? 1.0 / H(i, i) : 0.0;
    const Eigen::MatrixXd W = H.bottomLeftCorner(rest, s) * inv.asDiagonal();  // H_rs H_ss^-1
    out.H = H.bottomRightCorner(rest, rest);
    out.H.noalias() -= W * H.topRightCorner(s, rest);
    out.b = b.tail(rest) - W * b.head(s);
    out.m -= s;
  } else {
    out.H = std::move(H);
    out.b = std::move(b);
  }
  return out;
}

std::shared_ptr<MarginalizationPrior> MarginalizationInfo::Marginalize(double eps) const {
  // Tangent layout: dropped blocks first (the 1-dimensional ones, e.g. inverse depths, then the
  // others), then kept ones (k).
  std::unordered_map<const double*, int> offset;
  auto prior = std::make_shared<MarginalizationPrior>();
  int dropped_dim = 0, dropped_scalars = 0;
  for (const bool scalar : {true, false})
    for (double* b : order_)
      if (dropped_.count(b) && (TangentSizeOf(size_of_.at(b)) == 1) == scalar) {
        offset[b] = dropped_dim;
        dropped_dim += TangentSizeOf(size_of_.at(b));
        dropped_scalars += scalar;
      }
  for (const double* b : constant_)
    if (dropped_.count(b)) throw Error("marginalization: a block marked constant is dropped");
  int n = dropped_dim;
  for (double* b : order_)
    if (!dropped_.count(b) && !constant_.count(b)) {
      const int size = size_of_.at(b);
      offset[b] = n;
      prior->blocks_.push_back(b);
      prior->sizes_.push_back(size);
      prior->tangent_sizes_.push_back(TangentSizeOf(size));
      prior->tangent_offsets_.push_back(n - dropped_dim);
      prior->x0_.push_back(Eigen::Map<const Eigen::VectorXd>(b, size));
      n += TangentSizeOf(size);
    }
  const int k = n - dropped_dim;
  if (k == 0) throw Error("marginalization: every parameter block is dropped, nothing left for the prior");
  prior->tangent_dim_ = k;
  const Reduced reduced = linearization_ == Linearization::kWindowSolver && FitsWindowSolver()
                              ? LinearizeWithWindowSolver(eps)
                              : LinearizeDense(offset, dropped_scalars, n, eps);
  Eigen::MatrixXd Hs;
  Eigen::VectorXd bs;
  SchurComplementOfDropped(reduced.H, reduced.b, reduced.m, k, eps, &Hs, &bs);
  PriorFactor f = FactorPrior(Hs, bs, eps);
  prior->J_ = std::move(f.J);
  prior->r_ = std::move(f.r);
  prior->rank_ = f.rank;
  prior->information_ = std::move(f.information);
  return prior;
}

// ---------------------------------------------------------------- MarginalizationFactor

MarginalizationFactor::MarginalizationFactor(std::shared_ptr<const MarginalizationPrior> prior)
    : prior_(std::move(prior)) {
  if (!prior_) throw Error("marginalization factor: null prior");
  for (int size : prior_->block_sizes()) mutable_parameter_block_sizes()->push_back(size);
  set_num_residuals(prior_->tangent_dim());
}

bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const MarginalizationPrior& p = *prior_;
  const int n = p.tangent_dim();
  const Eigen::VectorXd dx = p.TangentDelta(parameters);
  Eigen::Map<Eigen::VectorXd>(residuals, n) = p.residual() + p.jacobian() * dx;
  if (!jacobians) return true;
  for (size_t k = 0; k < p.parameter_blocks().size(); ++k) {
    if (!jacobians[k]) continue;
    const int size = p.block_sizes()[k];
    const int off = p.tangent_offsets()[k];
    Eigen::Map<RowMatrix> Jk(jacobians[k], n, size);
    Jk.setZero();
    if (IsPoseBlock(size)) {
      // d(x [+] d [-] x0)/d d = blockdiag(I, Jr^-1(phi)), phi = Log(R0^T R).
      Mat6 D = Mat6::Identity();
      D.bottomRightCorner<3, 3>() = so3::RightJacobianInverse(dx.segment<3>(off + 3));
      Jk.leftCols<6>() = p.jacobian().middleCols<6>(off) * D;
    } else {
      Jk = p.jacobian().middleCols(off, size);
    }
  }
  return true;
}

double MarginalizationFactor::Linearize(double const* const* values, Eigen::MatrixXd* H, Eigen::VectorXd* g) const {
  const MarginalizationPrior& p = *prior_;
  const Eigen::VectorXd dx = p.TangentDelta(values);
  const Eigen::VectorXd r = p.residual() + p.jacobian() * dx;
  *g = p.jacobian().transpose() * r;
  *H = p.Information();
  for (size_t k = 0; k < p.parameter_blocks().size(); ++k) {
    if (!IsPoseBlock(p.block_sizes()[k])) continue;
    const int off = p.tangent_offsets()[k];
    Mat6 D = Mat6::Identity();
    D.bottomRightCorner<3, 3>() = so3::RightJacobianInverse(dx.segment<3>(off + 3));
    H->middleRows<6>(off) = D.transpose() * H->middleRows<6>(off);
    H->middleCols<6>(off) = H->middleCols<6>(off) * D;
    g->segment<6>(off) = D.transpose() * g->segment<6>(off);
  }
  return 0.5 * r.squaredNorm();
}

}  // namespace dkvins::backend
