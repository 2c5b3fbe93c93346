// The Gauss-Newton linearization of a window's residuals on the tangent space, shared by the
// window solver (window_solver.cpp) and the marginalization (marginalization.cpp), so that the
// prior is built from the same sums the solve used.
//
// Blocks are states (SolverState: poses on the SE3 tangent, others Euclidean) or eliminated
// scalars (every size-1 block that is not a state, e.g. an inverse depth; at most one per
// residual): their Hessian block is a scalar h_ll and their couplings to the states a few
// vectors, so they are Schur-complemented in closed form (ReduceSystem). Robust losses are folded
// in as Ceres' Corrector does (robust_correction.h); a MarginalizationFactor without a loss is
// linearized from its stored J^T J (MarginalizationFactor::Linearize).
#pragma once
#include <string>
#include <vector>

#include <Eigen/Core>

#include "backend/residual_term.h"
#include "backend/window_solver.h"

namespace dkvins::backend {

class MarginalizationFactor;

namespace linearization {

constexpr int kMaxTangent = 9;  // the largest state block (speed and biases)

// Where each block of each residual goes: a free state (>= 0), a constant block (kConstant) or
// an eliminated block (kLandmark - l for eliminated block l).
constexpr int kConstant = -1;
constexpr int kLandmark = -2;
inline int LandmarkOf(int code) { return kLandmark - code; }

struct Layout {
  std::vector<int> offset;   // per state: tangent offset, or -1 when constant
  std::vector<int> tangent;  // per state
  int n = 0;                 // reduced system size
  std::vector<double*> landmarks;  // the eliminated blocks
  std::vector<int> codes;       // per residual block, flattened
  std::vector<int> code_begin;  // per residual
  std::vector<const MarginalizationFactor*> prior;  // per residual: non-null for a marginalization prior
};

// Throws dkvins::Error for a state over kMaxTangent dimensions, residuals whose block count does
// not match their cost function, blocks of size > 1 that are not states, or two eliminated blocks
// in one residual.
Layout MakeLayout(const std::vector<SolverState>& states, const std::vector<ResidualTerm>& residuals);

// The Gauss-Newton system at one linearization point: states (H, g = J^T r; upper blocks filled)
// and, per eliminated block l, its scalar h_ll, g_l and its couplings H_{state,l}.
struct System {
  struct Coupling {
    int state;
    Eigen::Matrix<double, kMaxTangent, 1> w;
  };
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  std::vector<double> hll, gl;
  std::vector<std::vector<Coupling>> couplings;
  double cost = 0.0;
};

// Linearizes every residual at the current values into sys. Returns -1, or the index of the first
// residual that failed to evaluate or was not finite.
int Linearize(const Layout& L, const std::vector<ResidualTerm>& residuals, System* sys);

// Cost 1/2 sum rho(|r|^2) at the current values; false when a residual fails or is not finite.
bool EvaluateCost(const std::vector<ResidualTerm>& residuals, double* cost);

// The reduced system of the states for (H + mu D) d = -g with D = diag(H) clamped to [1e-6, 1e32]
// and the eliminated blocks Schur-complemented: S (full symmetric) and rhs. inv: per eliminated
// block its damped inverse h_ll, 0 where h_ll + mu D_ll <= min_pivot (then it couples nothing).
void ReduceSystem(const Layout& L, const System& sys, double mu, double min_pivot, Eigen::MatrixXd* S,
                  Eigen::VectorXd* rhs, std::vector<double>* inv);

double Damping(double h);

}  // namespace linearization
}  // namespace dkvins::backend
