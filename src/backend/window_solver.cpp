#include "backend/window_solver.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "backend/parameter_blocks.h"
#include "backend/window_linearization.h"
#include "core/error.h"

namespace dkvins::backend {
namespace {

using linearization::Damping;
using linearization::Layout;
using linearization::MakeLayout;
using linearization::System;

// Eliminated blocks whose damped h_ll is at most this carry no information in a step.
constexpr double kMinPivot = 1e-12;

// Linearizes every residual at the current values; false when one fails or is not finite.
bool LinearizeAll(const Layout& L, const std::vector<ResidualTerm>& residuals, System* sys) {
  return linearization::Linearize(L, residuals, sys) < 0;
}

// Solves (H + mu D) d = -g: dx (states) and dl (eliminated). Returns the model's cost decrease,
// or a negative value when the damped reduced system is not positive definite.
double SolveStep(const Layout& L, const System& sys, double mu, Eigen::VectorXd* dx, std::vector<double>* dl) {
  Eigen::MatrixXd S;
  Eigen::VectorXd rhs;
  std::vector<double> inv;
  linearization::ReduceSystem(L, sys, mu, kMinPivot, &S, &rhs, &inv);
  const size_t nl = L.landmarks.size();
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return -1.0;
  *dx = llt.solve(rhs);
  if (!dx->allFinite()) return -1.0;
  dl->assign(nl, 0.0);
  // Model decrease of the damped step: -g^T d - 1/2 d^T H d = 1/2 (-g^T d + mu d^T D d).
  double decrease = 0.0;
  for (int i = 0; i < L.n; ++i) decrease += -sys.g(i) * (*dx)(i) + mu * Damping(sys.H(i, i)) * (*dx)(i) * (*dx)(i);
  for (size_t l = 0; l < nl; ++l) {
    double coupled = sys.gl[l];
    for (const System::Coupling& a : sys.couplings[l])
      coupled += a.w.head(L.tangent[a.state]).dot(dx->segment(L.offset[a.state], L.tangent[a.state]));
    const double d = -coupled * inv[l];
    (*dl)[l] = d;
    decrease += -sys.gl[l] * d + mu * Damping(sys.hll[l]) * d * d;
  }
  return 0.5 * decrease;
}

// The values of every free state and eliminated block, to undo a rejected step.
struct Snapshot {
  std::vector<double> values;
};

Snapshot Save(const std::vector<SolverState>& states, const Layout& L) {
  Snapshot s;
  for (size_t i = 0; i < states.size(); ++i)
    if (L.offset[i] >= 0) s.values.insert(s.values.end(), states[i].x, states[i].x + states[i].size);
  for (double* x : L.landmarks) s.values.push_back(*x);
  return s;
}

void Restore(const Snapshot& s, const std::vector<SolverState>& states, const Layout& L) {
  size_t k = 0;
  for (size_t i = 0; i < states.size(); ++i)
    if (L.offset[i] >= 0)
      for (int j = 0; j < states[i].size; ++j) states[i].x[j] = s.values[k++];
  for (double* x : L.landmarks) *x = s.values[k++];
}

// x [+] d for every block; returns |d| / (|x| + tolerance) for the step-size test.
double ApplyStep(const std::vector<SolverState>& states, const Layout& L, const Eigen::VectorXd& dx,
                 const std::vector<double>& dl, double parameter_tolerance) {
  double x2 = 0.0, d2 = dx.squaredNorm();
  for (size_t i = 0; i < states.size(); ++i) {
    if (L.offset[i] < 0) continue;
    const SolverState& s = states[i];
    for (int j = 0; j < s.size; ++j) x2 += s.x[j] * s.x[j];
    if (s.pose) {
      PoseToBlock(PoseFromBlock(s.x).Plus(dx.segment<6>(L.offset[i])), s.x);
    } else {
      Eigen::Map<Eigen::VectorXd>(s.x, s.size) += dx.segment(L.offset[i], s.size);
    }
  }
  for (size_t l = 0; l < L.landmarks.size(); ++l) {
    x2 += *L.landmarks[l] * *L.landmarks[l];
    d2 += dl[l] * dl[l];
    *L.landmarks[l] += dl[l];
  }
  return std::sqrt(d2) / (std::sqrt(x2) + parameter_tolerance);
}

double MaxAbsGradient(const System& sys) {
  double m = sys.g.size() ? sys.g.cwiseAbs().maxCoeff() : 0.0;
  for (double v : sys.gl) m = std::max(m, std::abs(v));
  return m;
}

}  // namespace

std::optional<Eigen::MatrixXd> MarginalCovariance(const std::vector<SolverState>& states,
                                                  const std::vector<ResidualTerm>& residuals,
                                                  const std::vector<int>& which) {
  const Layout L = MakeLayout(states, residuals);
  System sys;
  if (!LinearizeAll(L, residuals, &sys)) return std::nullopt;
  Eigen::MatrixXd S;
  Eigen::VectorXd rhs;
  std::vector<double> inv;
  linearization::ReduceSystem(L, sys, 0.0, kMinPivot, &S, &rhs, &inv);
  std::vector<int> rows;
  for (int i : which) {
    if (i < 0 || i >= static_cast<int>(states.size()) || L.offset[i] < 0)
      throw Error(fmt::format("window solver: covariance asked of state {}, which is not a free state", i));
    for (int k = 0; k < L.tangent[i]; ++k) rows.push_back(L.offset[i] + k);
  }
  const int m = static_cast<int>(rows.size());
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(L.n, m);
  for (int k = 0; k < m; ++k) E(rows[k], k) = 1.0;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0).all()) return std::nullopt;
  const Eigen::MatrixXd X = ldlt.solve(E);
  Eigen::MatrixXd P(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) P(i, j) = 0.5 * (X(rows[i], j) + X(rows[j], i));
  if (!P.allFinite()) return std::nullopt;
  return P;
}

WindowSolverSummary SolveWindow(const std::vector<SolverState>& states, const std::vector<ResidualTerm>& residuals,
                                const WindowSolverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const Layout L = MakeLayout(states, residuals);
  WindowSolverSummary summary;
  System sys;
  if (!LinearizeAll(L, residuals, &sys)) return summary;
  summary.usable = true;
  summary.iterations = 1;
  summary.initial_cost = summary.final_cost = sys.cost;
  if (L.n == 0 && L.landmarks.empty()) return summary;
  double mu = options.initial_mu, nu = 2.0;
  Eigen::VectorXd dx;
  std::vector<double> dl;
  for (int it = 0; it < options.max_iterations; ++it) {
    if (MaxAbsGradient(sys) <= options.gradient_tolerance) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > options.max_time_s) break;
    const double model = SolveStep(L, sys, mu, &dx, &dl);
    if (!(model > 0.0)) {  // not a descent step at this damping
      mu *= nu;
      nu *= 2.0;
      continue;
    }
    const Snapshot before = Save(states, L);
    const double relative_step = ApplyStep(states, L, dx, dl, options.parameter_tolerance);
    double cost = 0.0;
    const bool evaluated = linearization::EvaluateCost(residuals, &cost);
    const double gain = evaluated ? (sys.cost - cost) / model : -1.0;
    if (!(gain > options.min_relative_decrease)) {
      Restore(before, states, L);
      mu *= nu;
      nu *= 2.0;
      if (relative_step <= options.parameter_tolerance) break;
      continue;
    }
    const double decrease = sys.cost - cost;
    mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * gain - 1.0, 3));
    nu = 2.0;
    ++summary.accepted_steps;
    summary.final_cost = cost;
    if (decrease <= options.function_tolerance * sys.cost || relative_step <= options.parameter_tolerance) break;
    if (it + 1 == options.max_iterations) break;  // no step left to use a new linearization
    if (!LinearizeAll(L, residuals, &sys)) {  // cannot happen after a finite cost; keep the accepted values
      break;
    }
    ++summary.iterations;
  }
  return summary;
}

}  // namespace dkvins::backend
