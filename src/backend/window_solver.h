// The sliding window's nonlinear least-squares solver: Levenberg-Marquardt on the tangent space
// with the inverse depths eliminated in closed form (Schur complement), the reduced system over
// the states dense (a window of ~11 frames is ~170 unknowns).
//
// Written for this problem's structure (as Basalt solves its window): every visual residual
// touches one inverse depth, so each depth's block of the Hessian is a scalar and its Schur
// update is a rank-1 outer product over the few states it sees. A general solver (Ceres) spends
// most of its time on bookkeeping here: building a Problem per frame, dynamic-size block
// products, per-block checks (callgrind, issue 14).
//
// Cost: 1/2 sum_i rho_i(|r_i(x)|^2), robust losses folded in as Ceres' Corrector does
// (robust_correction.h), so solutions match a Ceres solve of the same residuals. Steps:
// (H + mu D) dx = -g with D = diag(H) clamped to [1e-6, 1e32], mu adapted by the gain ratio
// (Nielsen, "Damping parameter in Marquardt's method", 1999); termination as Ceres' (relative cost
// change, gradient, step size), the cost tolerance looser than its default (see below).
// Deterministic: sums in the residuals' order. The linearization: window_linearization.h.
#pragma once
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "backend/residual_term.h"

namespace dkvins::backend {

// A state the solver moves: pose blocks (7 doubles, parameter_blocks.h) on the SE3 tangent (6),
// every other block Euclidean. Constant blocks are read, never moved.
struct SolverState {
  double* x = nullptr;
  int size = 0;
  bool pose = false;
  bool constant = false;
};

struct WindowSolverOptions {
  int max_iterations = 8;           // steps tried (accepted or not), as Ceres' max_num_iterations
  double max_time_s = 1e6;          // checked between iterations
  // |cost change| / cost below this: converged. Looser than Ceres' 1e-6: after the first two steps
  // a window's cost drops by a median 2e-6 per step (easy_seed1, stereo_imu), which moves nothing
  // that the ATE sees; 1e-3 takes 2.2 instead of 4.3 linearizations per frame, ATE easy 0.5711 ->
  // 0.5711 cm, aggressive 0.7619 -> 0.7635 cm, mono easy 0.9774 -> 0.9774 cm (deterministic, seed 1).
  double function_tolerance = 1e-3;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  double initial_mu = 1e-8;         // nearly Gauss-Newton first: the window has weak directions that a
                                    // larger damping crawls along (8 steps where Ceres' DOGLEG takes 3-4)
  double min_relative_decrease = 1e-3;
};

struct WindowSolverSummary {
  int iterations = 0;          // linearizations, the first at the starting point included
  int accepted_steps = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool usable = false;         // false: the start could not be evaluated (values unchanged)
};

// Minimizes over the non-constant states and every block of size 1 that is not a state (the
// eliminated ones: inverse depths; each residual may touch at most one). Values are updated in
// place. Throws dkvins::Error for residuals that name an unknown block of size > 1 or two
// eliminated blocks.
WindowSolverSummary SolveWindow(const std::vector<SolverState>& states, const std::vector<ResidualTerm>& residuals,
                                const WindowSolverOptions& options);

// Covariance of the states `which` (indices into states, each free) at the current values: the
// inverse of the Gauss-Newton information J^T J (losses folded in as in the solve) with the
// eliminated blocks Schur-complemented, rows and columns in the tangent order of `which`.
// nullopt when the information is singular or a residual fails to evaluate.
std::optional<Eigen::MatrixXd> MarginalCovariance(const std::vector<SolverState>& states,
                                                  const std::vector<ResidualTerm>& residuals,
                                                  const std::vector<int>& which);

}  // namespace dkvins::backend
