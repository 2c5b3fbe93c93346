// Marginalization of sliding-window states into a linear prior (Schur complement).
//
// Derivation (Gauss-Newton on the tangent space, see e.g. Sibley et al., "Sliding Window
// Filter with Application to Planetary Landing", JFR 2010): linearizing all residual blocks
// that touch a dropped state at the current estimate, r(x [+] d) ~ r + J d, gives the cost
//     1/2 |r + J d|^2 = 1/2 d^T H d - b^T d + c,   H = J^T J,  b = -J^T r.
// With d = (d_m dropped, d_k kept), minimising over d_m leaves
//     H* = H_kk - H_km H_mm^+ H_mk,   b* = b_k - H_km H_mm^+ b_m.
// The prior is written as a residual r_p + J_p d_k with J_p^T J_p = H* and J_p^T r_p = -b*:
// with H* = V diag(l) V^T (eigenvalues l <= eps clamped to 0),
//     J_p = diag(sqrt(l)) V^T,   r_p = -diag(1/sqrt(l)) V^T b*.
// Robust losses are folded in exactly like Ceres' Corrector (Triggs et al., "Bundle
// Adjustment - A Modern Synthesis", sec. 4.3), so the prior's gradient and Gauss-Newton
// Hessian match what Ceres optimised.
//
// Parameter blocks are identified by address. Blocks of kPoseSize (7) doubles use the
// PoseManifold (6-dim tangent, plus/minus of SE3::Plus/Minus); all others are Euclidean.
//
// Estimator pattern:
//   MarginalizationInfo info;
//   info.AddResidualBlock(cost, loss, {pose0, sb0, pose1, sb1}, {0, 1});  // drop pose0, sb0
//   ... every factor that touches a dropped block (incl. the previous prior) ...
//   std::shared_ptr<MarginalizationPrior> prior = info.Marginalize();   // reads values now
//   drop the marginalized states; the kept blocks stay where they are (the estimator's
//   WindowSlots); a caller that copies kept blocks to new memory re-points the prior with
//   prior->Remap({{old_addr, new_addr}, ...});  // every kept block, identity entries allowed
//   problem.AddResidualBlock(new MarginalizationFactor(prior), nullptr, prior->parameter_blocks());
#pragma once
#include <memory>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>
#include <Eigen/Core>

#include "backend/residual_term.h"

namespace dkvins::backend {

// The linear prior left by a marginalization: residual r + J (x [-] x0) over the kept blocks.
class MarginalizationPrior {
 public:
  // Kept blocks at their current addresses, in a deterministic order (first appearance).
  const std::vector<double*>& parameter_blocks() const { return blocks_; }
  const std::vector<int>& block_sizes() const { return sizes_; }           // ambient
  const std::vector<int>& tangent_sizes() const { return tangent_sizes_; }
  const std::vector<int>& tangent_offsets() const { return tangent_offsets_; }
  int tangent_dim() const { return tangent_dim_; }
  // Linearization point (ambient values of each kept block at Marginalize() time).
  const std::vector<Eigen::VectorXd>& linearization_point() const { return x0_; }
  const Eigen::MatrixXd& jacobian() const { return J_; }  // tangent_dim x tangent_dim
  const Eigen::VectorXd& residual() const { return r_; }  // at the linearization point
  const Eigen::MatrixXd& Information() const { return information_; }  // H* = J^T J
  int rank() const { return rank_; }

  // Re-points the kept blocks after the window shift: old address -> new address. Every kept
  // block must appear in the map (map it to itself to keep it); throws dkvins::Error naming
  // the first missing block otherwise, leaving the prior unchanged.
  void Remap(const std::unordered_map<const double*, double*>& old_to_new);

  // Tangent difference x [-] x0 of all kept blocks, read from the given block values.
  Eigen::VectorXd TangentDelta(double const* const* values) const;

 private:
  friend class MarginalizationInfo;
  std::vector<double*> blocks_;
  std::vector<int> sizes_, tangent_sizes_, tangent_offsets_;
  int tangent_dim_ = 0;
  int rank_ = 0;
  std::vector<Eigen::VectorXd> x0_;
  Eigen::MatrixXd J_;
  Eigen::VectorXd r_;
  Eigen::MatrixXd information_;
};

// Collects the residual blocks to marginalize and produces the prior.
class MarginalizationInfo {
 public:
  // cost must stay valid until Marginalize(); loss may be null (squared loss). drop_indices
  // index into blocks; a block dropped by any residual is dropped everywhere. Throws
  // dkvins::Error for mismatching block counts/sizes or out-of-range indices.
  void AddResidualBlock(std::shared_ptr<const ceres::CostFunction> cost,
                        std::shared_ptr<const ceres::LossFunction> loss, std::vector<double*> blocks,
                        const std::vector<int>& drop_indices = {});

  // Linearizes every residual block at the values currently stored at the block addresses,
  // Schur-complements the dropped blocks and returns the prior on the kept ones. Throws
  // dkvins::Error when an evaluation fails or is not finite, or when no block is kept.
  // eps: eigenvalue clamp for H_mm^+ and H*.
  std::shared_ptr<MarginalizationPrior> Marginalize(double eps = 1e-8) const;

  // How Marginalize() linearizes. kWindowSolver (the default): the window solver's linearization
  // (window_linearization.h: fixed-size products, the dropped scalars such as inverse depths
  // eliminated in closed form, a previous prior from its stored J^T J). kDense: every block's
  // Jacobian times its manifold's into one dense H, the reference. Same prior up to rounding;
  // kWindowSolver falls back to kDense where its layout does not fit (a kept or dropped block over
  // 9 tangent dimensions, two dropped scalars in one residual, a dropped scalar in a prior).
  enum class Linearization { kWindowSolver, kDense };
  void set_linearization(Linearization how) { linearization_ = how; }

  int num_residual_blocks() const { return static_cast<int>(residuals_.size()); }

  // A block the solves never move (e.g. a calibration held fixed for the whole run): read, neither
  // dropped nor kept, its Jacobians not evaluated. The prior leaves it out; with the block at its
  // value that is exactly the prior with it (the kept blocks' part of H* and b* does not depend on a
  // block that is neither dropped nor moved), with fewer dimensions. Throws dkvins::Error at
  // Marginalize() when a constant block is also dropped.
  void SetConstant(const double* block) { constant_.insert(block); }

 private:
  std::vector<ResidualTerm> residuals_;
  std::vector<double*> order_;  // all blocks by first appearance
  std::unordered_map<const double*, int> size_of_;
  std::unordered_set<const double*> dropped_;
  std::unordered_set<const double*> constant_;
  Linearization linearization_ = Linearization::kWindowSolver;

  // H (full symmetric) and b = -J^T r over the dropped blocks left for the dense Schur complement
  // (first, m of them) and the kept ones, the independent dropped scalars already eliminated.
  struct Reduced;
  bool FitsWindowSolver() const;
  Reduced LinearizeDense(const std::unordered_map<const double*, int>& offset, int scalars, int n, double eps) const;
  Reduced LinearizeWithWindowSolver(double eps) const;
};

// Ceres cost of a prior: residual r + J (x [-] x0). Jacobian of a pose block: d r / d tangent
// in the first 6 columns (including the exact d(x [-] x0)/d tangent = blockdiag(I, Jr^-1)),
// 7th column zero. Add it with prior->parameter_blocks().
class MarginalizationFactor : public ceres::CostFunction {
 public:
  explicit MarginalizationFactor(std::shared_ptr<const MarginalizationPrior> prior);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  const MarginalizationPrior& prior() const { return *prior_; }
  // The Gauss-Newton terms at `values` on the kept blocks' tangent space, in the prior's layout:
  // H = D^T J^T J D, g = D^T J^T r, returns the cost 1/2 |r|^2 (D as in Evaluate). For a solver
  // that accumulates J^T J itself: n^2 work from the stored J^T J instead of the n^3 product.
  double Linearize(double const* const* values, Eigen::MatrixXd* H, Eigen::VectorXd* g) const;

 private:
  std::shared_ptr<const MarginalizationPrior> prior_;
};

}  // namespace dkvins::backend
