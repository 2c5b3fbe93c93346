#include "backend/window_solver.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <unordered_map>

#include <fmt/format.h>

#include "backend/marginalization.h"
#include "backend/parameter_blocks.h"
#include "backend/robust_correction.h"
#include "core/error.h"

namespace dkvins::backend {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr int kMaxTangent = 9;  // the largest state block (speed and biases)

// Where each block of each residual goes: a free state (>= 0), a constant block (kConstant) or
// an eliminated block (kLandmark - l for landmark l).
constexpr int kConstant = -1;
constexpr int kLandmark = -2;
int LandmarkOf(int code) { return kLandmark - code; }

struct Layout {
  std::vector<int> offset;   // per state: tangent offset, or -1 when constant
  std::vector<int> tangent;  // per state
  int n = 0;                 // reduced system size
  std::vector<double*> landmarks;
  std::vector<int> codes;       // per residual block, flattened
  std::vector<int> code_begin;  // per residual
  std::vector<const MarginalizationFactor*> prior;  // per residual: non-null for a marginalization prior
};

Layout MakeLayout(const std::vector<SolverState>& states, const std::vector<ResidualTerm>& residuals) {
  Layout L;
  std::unordered_map<const double*, int> code_of;
  for (size_t i = 0; i < states.size(); ++i) {
    const SolverState& s = states[i];
    const int tangent = s.pose ? kPoseTangentSize : s.size;
    if (tangent > kMaxTangent)
      throw Error(fmt::format("window solver: state {} has {} tangent dimensions (at most {})", i, tangent, kMaxTangent));
    L.tangent.push_back(tangent);
    L.offset.push_back(s.constant ? -1 : L.n);
    if (!s.constant) L.n += tangent;
    code_of[s.x] = s.constant ? kConstant : static_cast<int>(i);
  }
  for (size_t ri = 0; ri < residuals.size(); ++ri) {
    const ResidualTerm& res = residuals[ri];
    const std::vector<int32_t>& sizes = res.cost->parameter_block_sizes();
    if (sizes.size() != res.blocks.size())
      throw Error(fmt::format("window solver: residual {} names {} blocks, its cost function has {}", ri,
                              res.blocks.size(), sizes.size()));
    L.code_begin.push_back(static_cast<int>(L.codes.size()));
    L.prior.push_back(res.loss ? nullptr : dynamic_cast<const MarginalizationFactor*>(res.cost.get()));
    int landmarks_here = 0;
    for (size_t j = 0; j < res.blocks.size(); ++j) {
      auto it = code_of.find(res.blocks[j]);
      if (it == code_of.end()) {
        if (sizes[j] != 1)
          throw Error(fmt::format("window solver: residual {} block {} (size {}) is neither a state nor an inverse "
                                  "depth",
                                  ri, j, sizes[j]));
        it = code_of.emplace(res.blocks[j], kLandmark - static_cast<int>(L.landmarks.size())).first;
        L.landmarks.push_back(res.blocks[j]);
      }
      if (it->second <= kLandmark && ++landmarks_here > 1)
        throw Error(fmt::format("window solver: residual {} couples two eliminated blocks", ri));
      L.codes.push_back(it->second);
    }
  }
  L.code_begin.push_back(static_cast<int>(L.codes.size()));
  return L;
}

// The Gauss-Newton system at one linearization point: states (H, g; upper blocks filled) and, per
// eliminated block l, its scalar h_ll, g_l and its couplings to the states H_{state,l}.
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

double LossOf(const ResidualTerm& res, double s) {
  if (!res.loss) return s;
  double rho[3];
  res.loss->Evaluate(s, rho);
  return rho[0];
}

// Cost at the current values; false when a residual fails or is not finite.
bool EvaluateCost(const std::vector<ResidualTerm>& residuals, double* cost) {
  Eigen::VectorXd r;
  double sum = 0.0;
  for (const ResidualTerm& res : residuals) {
    r.resize(res.cost->num_residuals());
    if (!res.cost->Evaluate(res.blocks.data(), r.data(), nullptr) || !r.allFinite()) return false;
    sum += LossOf(res, r.squaredNorm());
  }
  *cost = 0.5 * sum;
  return std::isfinite(*cost);
}

System::Coupling& CouplingFor(std::vector<System::Coupling>& list, int state) {
  for (System::Coupling& c : list)
    if (c.state == state) return c;
  list.push_back({state, Eigen::Matrix<double, kMaxTangent, 1>::Zero()});
  return list.back();
}

// Per-residual scratch, reused: ambient Jacobians as the cost function writes them, then the
// whitened tangent Jacobian of the free blocks packed side by side (columns: free states in
// block order, the eliminated block last).
struct Scratch {
  std::vector<std::vector<double>> ambient;
  std::vector<double*> jptr;
  Eigen::VectorXd r;
  Eigen::MatrixXd packed, local;  // nr x T, T x T
  Eigen::VectorXd local_g;
  struct Column {
    int state;  // -1: the eliminated block
    int col, tangent;
  };
  std::vector<Column> columns;
};

// Adds one linearized residual (packed tangent Jacobian Jp, whitened residual r) to sys.
void Accumulate(const Layout& L, const Scratch& sc, int landmark, System* sys) {
  const int T = static_cast<int>(sc.packed.cols());
  const auto Jp = sc.packed.leftCols(T);
  Eigen::MatrixXd& local = const_cast<Eigen::MatrixXd&>(sc.local);
  Eigen::VectorXd& local_g = const_cast<Eigen::VectorXd&>(sc.local_g);
  // Small products (2 x 13 for a reprojection): coefficient loops, not Eigen's blocked GEMM,
  // whose setup costs more than the arithmetic at these sizes (callgrind).
  local.noalias() = Jp.transpose().lazyProduct(Jp);
  local_g.noalias() = Jp.transpose().lazyProduct(sc.r);
  int lc = -1;
  for (const Scratch::Column& a : sc.columns) {
    if (a.state < 0) {
      lc = a.col;
      continue;
    }
    const int oa = L.offset[a.state];
    sys->g.segment(oa, a.tangent) += local_g.segment(a.col, a.tangent);
    for (const Scratch::Column& b : sc.columns) {
      if (b.state < 0) continue;
      const int ob = L.offset[b.state];
      if (ob < oa) continue;  // upper blocks only
      sys->H.block(oa, ob, a.tangent, b.tangent) += local.block(a.col, b.col, a.tangent, b.tangent);
    }
  }
  if (lc < 0) return;
  sys->hll[landmark] += local(lc, lc);
  sys->gl[landmark] += local_g(lc);
  for (const Scratch::Column& a : sc.columns)
    if (a.state >= 0) CouplingFor(sys->couplings[landmark], a.state).w.head(a.tangent) += local.block(a.col, lc, a.tangent, 1);
}

// The marginalization prior from its stored J^T J (its rows are as many as the window's unknowns:
// the generic path's J^T J would be most of a linearization).
bool AccumulatePrior(const Layout& L, const MarginalizationFactor& prior, const std::vector<double*>& blocks,
                     const int* code, System* sys) {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  const double cost = prior.Linearize(blocks.data(), &H, &g);
  if (!std::isfinite(cost) || !H.allFinite() || !g.allFinite()) return false;
  sys->cost += cost;
  const MarginalizationPrior& p = prior.prior();
  for (size_t a = 0; a < blocks.size(); ++a) {
    if (code[a] <= kLandmark) throw Error("window solver: the marginalization prior holds an eliminated block");
    if (code[a] < 0) continue;
    const int oa = L.offset[code[a]], ta = p.tangent_sizes()[a], pa = p.tangent_offsets()[a];
    sys->g.segment(oa, ta) += g.segment(pa, ta);
    for (size_t b = 0; b < blocks.size(); ++b) {
      if (code[b] < 0) continue;
      const int ob = L.offset[code[b]], tb = p.tangent_sizes()[b], pb = p.tangent_offsets()[b];
      if (ob < oa) continue;
      sys->H.block(oa, ob, ta, tb) += H.block(pa, pb, ta, tb);
    }
  }
  return true;
}

// A 2-row residual (the reprojections, most of the window) with fixed-size blocks: pose blocks
// (tangent 6) and scalars (inverse depth, td). Same sums as the generic path.
bool LinearizeReprojection(const Layout& L, const ResidualTerm& res, const int* code, Scratch* sc, System* sys) {
  using Mat26 = Eigen::Matrix<double, 2, 6>;
  const size_t nb = res.blocks.size();
  const std::vector<int32_t>& sizes = res.cost->parameter_block_sizes();
  constexpr size_t kMaxBlocks = 8;
  if (nb > kMaxBlocks) return false;
  double ambient[kMaxBlocks][2 * kPoseSize];
  double* jptr[kMaxBlocks];
  for (size_t j = 0; j < nb; ++j) {
    if (sizes[j] != kPoseSize && sizes[j] != 1)
      throw Error(fmt::format("window solver: a 2-row residual with a block of size {}", sizes[j]));
    jptr[j] = code[j] == kConstant ? nullptr : ambient[j];
  }
  Eigen::Vector2d r;
  if (!res.cost->Evaluate(res.blocks.data(), r.data(), jptr) || !r.allFinite()) return false;
  Mat26 J[kMaxBlocks];
  for (size_t j = 0; j < nb; ++j) {
    if (!jptr[j]) continue;
    J[j].setZero();
    if (sizes[j] == kPoseSize) {
      J[j] = Eigen::Map<const Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor>>(jptr[j]).leftCols<6>();
    } else {
      J[j].col(0) = Eigen::Map<const Eigen::Vector2d>(jptr[j]);
    }
    if (!J[j].allFinite()) return false;
  }
  const double s = r.squaredNorm();
  sys->cost += 0.5 * LossOf(res, s);
  if (res.loss) {
    const LossCorrection c = CorrectionFor(*res.loss, s);
    for (size_t j = 0; j < nb; ++j)
      if (jptr[j]) CorrectJacobian(c, r, J[j]);
    CorrectResidual(c, r);
  }
  int landmark = -1;
  size_t jl = 0;
  for (size_t j = 0; j < nb; ++j)
    if (code[j] <= kLandmark) landmark = LandmarkOf(code[j]), jl = j;
  if (landmark >= 0) {
    sys->hll[landmark] += J[jl].col(0).squaredNorm();
    sys->gl[landmark] += J[jl].col(0).dot(r);
  }
  for (size_t a = 0; a < nb; ++a) {
    if (code[a] < 0) continue;
    const int oa = L.offset[code[a]], ta = L.tangent[code[a]];
    if (ta == 6) {
      sys->g.segment<6>(oa).noalias() += J[a].transpose() * r;
    } else {
      sys->g.segment(oa, ta).noalias() += J[a].leftCols(ta).transpose() * r;
    }
    for (size_t b = 0; b < nb; ++b) {
      if (code[b] < 0) continue;
      const int ob = L.offset[code[b]], tb = L.tangent[code[b]];
      if (ob < oa) continue;  // upper blocks only
      if (ta == 6 && tb == 6) {
        sys->H.block<6, 6>(oa, ob).noalias() += J[a].transpose() * J[b];
      } else {
        sys->H.block(oa, ob, ta, tb).noalias() += J[a].leftCols(ta).transpose() * J[b].leftCols(tb);
      }
    }
    if (landmark >= 0) {
      auto& w = CouplingFor(sys->couplings[landmark], code[a]).w;
      if (ta == 6) {
        w.head<6>().noalias() += J[a].transpose() * J[jl].col(0);
      } else {
        w.head(ta).noalias() += J[a].leftCols(ta).transpose() * J[jl].col(0);
      }
    }
  }
  return true;
}

// Linearizes every residual at the current values into sys; false when one fails or is not finite.
bool Linearize(const Layout& L, const std::vector<ResidualTerm>& residuals, System* sys) {
  sys->H.setZero(L.n, L.n);
  sys->g.setZero(L.n);
  const size_t nl = L.landmarks.size();
  sys->hll.assign(nl, 0.0);
  sys->gl.assign(nl, 0.0);
  sys->couplings.resize(nl);
  for (auto& c : sys->couplings) c.clear();
  sys->cost = 0.0;
  Scratch sc;
  for (size_t ri = 0; ri < residuals.size(); ++ri) {
    const ResidualTerm& res = residuals[ri];
    const int nr = res.cost->num_residuals();
    const size_t nb = res.blocks.size();
    const int* code = &L.codes[L.code_begin[ri]];
    if (L.prior[ri]) {
      if (!AccumulatePrior(L, *L.prior[ri], res.blocks, code, sys)) return false;
      continue;
    }
    if (nr == 2) {
      if (!LinearizeReprojection(L, res, code, &sc, sys)) return false;
      continue;
    }
    const std::vector<int32_t>& sizes = res.cost->parameter_block_sizes();
    sc.r.resize(nr);
    if (sc.ambient.size() < nb) sc.ambient.resize(nb), sc.jptr.resize(nb);
    sc.columns.clear();
    int T = 0, landmark = -1;
    for (size_t j = 0; j < nb; ++j) {
      sc.jptr[j] = nullptr;
      if (code[j] == kConstant) continue;
      std::vector<double>& buf = sc.ambient[j];
      if (buf.size() < static_cast<size_t>(nr * sizes[j])) buf.resize(static_cast<size_t>(nr * sizes[j]));
      sc.jptr[j] = buf.data();
      if (code[j] <= kLandmark) {
        landmark = LandmarkOf(code[j]);
        continue;  // packed last
      }
      sc.columns.push_back({code[j], T, L.tangent[code[j]]});
      T += L.tangent[code[j]];
    }
    if (!res.cost->Evaluate(res.blocks.data(), sc.r.data(), sc.jptr.data()) || !sc.r.allFinite()) return false;
    // Pack: a pose block's tangent Jacobian is its first 6 columns (PoseManifold::PlusJacobian = [I6; 0]).
    sc.packed.resize(nr, T + (landmark >= 0 ? 1 : 0));
    size_t k = 0;
    for (size_t j = 0; j < nb; ++j) {
      if (!sc.jptr[j]) continue;
      const Eigen::Map<const RowMatrix> Ja(sc.jptr[j], nr, sizes[j]);
      if (code[j] <= kLandmark) {
        sc.packed.col(T) = Ja.col(0);
        continue;
      }
      const Scratch::Column& c = sc.columns[k++];
      sc.packed.middleCols(c.col, c.tangent) = Ja.leftCols(c.tangent);
    }
    if (landmark >= 0) sc.columns.push_back({-1, T, 1});
    if (!sc.packed.allFinite()) return false;
    const double s = sc.r.squaredNorm();
    sys->cost += 0.5 * LossOf(res, s);
    if (res.loss) {
      const LossCorrection c = CorrectionFor(*res.loss, s);
      CorrectJacobian(c, sc.r, sc.packed);
      CorrectResidual(c, sc.r);
    }
    Accumulate(L, sc, landmark, sys);
  }
  return std::isfinite(sys->cost);
}

double Damping(double h) { return std::clamp(h, 1e-6, 1e32); }

// The reduced system of the states, S dx = rhs, for (H + mu D) d = -g with the eliminated blocks
// Schur-complemented (full symmetric S); inv: the eliminated blocks' damped inverse h_ll (0 for a
// block without information, which then couples nothing).
void ReduceSystem(const Layout& L, const System& sys, double mu, Eigen::MatrixXd* S_out, Eigen::VectorXd* rhs_out,
                  std::vector<double>* inv_out) {
  Eigen::MatrixXd& S = *S_out;
  Eigen::VectorXd& rhs = *rhs_out;
  std::vector<double>& inv = *inv_out;
  S = sys.H;
  rhs = -sys.g;
  for (int i = 0; i < L.n; ++i) S(i, i) += mu * Damping(sys.H(i, i));
  const size_t nl = L.landmarks.size();
  inv.assign(nl, 0.0);
  for (size_t l = 0; l < nl; ++l) {
    const double h = sys.hll[l] + mu * Damping(sys.hll[l]);
    if (!(h > 1e-12)) continue;
    inv[l] = 1.0 / h;
    const auto& cs = sys.couplings[l];
    for (const System::Coupling& a : cs) {
      const int oa = L.offset[a.state], ta = L.tangent[a.state];
      rhs.segment(oa, ta).noalias() += a.w.head(ta) * (sys.gl[l] * inv[l]);
      for (const System::Coupling& b : cs) {
        const int ob = L.offset[b.state], tb = L.tangent[b.state];
        if (ob < oa) continue;
        if (ta == 6 && tb == 6) {
          S.block<6, 6>(oa, ob).noalias() -= (a.w.head<6>() * inv[l]) * b.w.head<6>().transpose();
        } else {
          S.block(oa, ob, ta, tb).noalias() -= (a.w.head(ta) * inv[l]) * b.w.head(tb).transpose();
        }
      }
    }
  }
  S.triangularView<Eigen::StrictlyLower>() = S.transpose();
}

// Solves (H + mu D) d = -g: dx (states) and dl (eliminated). Returns the model's cost decrease,
// or a negative value when the damped reduced system is not positive definite.
double SolveStep(const Layout& L, const System& sys, double mu, Eigen::VectorXd* dx, std::vector<double>* dl) {
  Eigen::MatrixXd S;
  Eigen::VectorXd rhs;
  std::vector<double> inv;
  ReduceSystem(L, sys, mu, &S, &rhs, &inv);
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
  if (!Linearize(L, residuals, &sys)) return std::nullopt;
  Eigen::MatrixXd S;
  Eigen::VectorXd rhs;
  std::vector<double> inv;
  ReduceSystem(L, sys, 0.0, &S, &rhs, &inv);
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
  if (!Linearize(L, residuals, &sys)) return summary;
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
    const bool evaluated = EvaluateCost(residuals, &cost);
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
    if (!Linearize(L, residuals, &sys)) {  // cannot happen after a finite cost; keep the accepted values
      break;
    }
    ++summary.iterations;
  }
  return summary;
}

}  // namespace dkvins::backend
