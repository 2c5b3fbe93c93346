#include "backend/window_linearization.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

#include "backend/marginalization.h"
#include "backend/parameter_blocks.h"
#include "backend/robust_correction.h"
#include "core/error.h"

namespace dkvins::backend::linearization {
namespace {

double LossOf(const ResidualTerm& res, double s) {
  if (!res.loss) return s;
  double rho[3];
  res.loss->Evaluate(s, rho);
  return rho[0];
}

System::Coupling& CouplingFor(std::vector<System::Coupling>& list, int state) {
  for (System::Coupling& c : list)
    if (c.state == state) return c;
  list.push_back({state, Eigen::Matrix<double, kMaxTangent, 1>::Zero()});
  return list.back();
}

// Per-residual scratch, reused across residuals: the ambient Jacobians as the cost functions write
// them (row-major) and the tangent Jacobians with R rows (fixed for R = 2: no heap, unrolled
// products) and kMaxTangent columns; those past a block's tangent size are never read (the loss
// correction works column by column, so it may run over all of them with fixed sizes).
template <int R>
struct Buffers {
  std::vector<std::vector<double>> ambient;
  std::vector<double*> jptr;
  std::vector<Eigen::Matrix<double, R, kMaxTangent>> tangent;
  Eigen::Matrix<double, R, 1> r;
};

// dst += A^T B as coefficient loops (Eigen's blocked GEMM costs more than the arithmetic at these
// sizes, callgrind).
template <typename Dst, typename A, typename B>
void AddTransposeProduct(Dst&& dst, const A& Ja, const B& Jb) {
  dst.noalias() += Ja.transpose().lazyProduct(Jb);
}

// One residual with R rows (2: the reprojections, most of the window; Eigen::Dynamic: the rest).
// The tangent Jacobian of a block is the first `tangent` columns of its ambient one (a pose's
// PoseManifold::PlusJacobian is [I6; 0]); the loss correction is applied to those.
template <int R>
bool LinearizeTerm(const Layout& L, const ResidualTerm& res, const int* code, Buffers<R>* buf, System* sys) {
  const int nr = res.cost->num_residuals();
  const size_t nb = res.blocks.size();
  const std::vector<int32_t>& sizes = res.cost->parameter_block_sizes();
  using Tangent = Eigen::Matrix<double, R, kMaxTangent>;
  if (buf->ambient.size() < nb) {
    buf->ambient.resize(nb);
    buf->jptr.resize(nb);
    buf->tangent.resize(nb, Tangent::Zero(R == Eigen::Dynamic ? 0 : R, kMaxTangent));
  }
  for (size_t j = 0; j < nb; ++j) {
    buf->jptr[j] = nullptr;
    if (code[j] == kConstant) continue;
    std::vector<double>& a = buf->ambient[j];
    if (a.size() < static_cast<size_t>(nr * sizes[j])) a.resize(static_cast<size_t>(nr * sizes[j]));
    buf->jptr[j] = a.data();
  }
  Eigen::Matrix<double, R, 1>& r = buf->r;
  r.resize(nr);
  if (!res.cost->Evaluate(res.blocks.data(), r.data(), buf->jptr.data()) || !r.allFinite()) return false;
  auto& J = buf->tangent;
  for (size_t j = 0; j < nb; ++j) {
    if (!buf->jptr[j]) continue;
    const int t = code[j] <= kLandmark ? 1 : L.tangent[code[j]];
    if (J[j].rows() != nr) J[j].setZero(nr, kMaxTangent);
    J[j].leftCols(t) = Eigen::Map<const Eigen::Matrix<double, R, Eigen::Dynamic, Eigen::RowMajor>, 0,
                                  Eigen::OuterStride<>>(buf->jptr[j], nr, t, Eigen::OuterStride<>(sizes[j]));
    if (!J[j].leftCols(t).allFinite()) return false;
  }
  const double s = r.squaredNorm();
  sys->cost += 0.5 * LossOf(res, s);
  if (res.loss) {
    const LossCorrection c = CorrectionFor(*res.loss, s);
    for (size_t j = 0; j < nb; ++j)
      if (buf->jptr[j]) CorrectJacobian(c, r, J[j]);  // all kMaxTangent columns: fixed-size loops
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
    const auto Ja = J[a].leftCols(ta);
    if (ta == 6)
      AddTransposeProduct(sys->g.segment<6>(oa), J[a].template leftCols<6>(), r);
    else
      AddTransposeProduct(sys->g.segment(oa, ta), Ja, r);
    for (size_t b = 0; b < nb; ++b) {
      if (code[b] < 0) continue;
      const int ob = L.offset[code[b]], tb = L.tangent[code[b]];
      if (ob < oa) continue;  // upper blocks only
      if (ta == 6 && tb == 6)
        AddTransposeProduct(sys->H.block<6, 6>(oa, ob), J[a].template leftCols<6>(), J[b].template leftCols<6>());
      else
        AddTransposeProduct(sys->H.block(oa, ob, ta, tb), Ja, J[b].leftCols(tb));
    }
    if (landmark >= 0) {
      auto& w = CouplingFor(sys->couplings[landmark], code[a]).w;
      if (ta == 6)
        AddTransposeProduct(w.head<6>(), J[a].template leftCols<6>(), J[jl].col(0));
      else
        AddTransposeProduct(w.head(ta), Ja, J[jl].col(0));
    }
  }
  return true;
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

}  // namespace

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

int Linearize(const Layout& L, const std::vector<ResidualTerm>& residuals, System* sys) {
  sys->H.setZero(L.n, L.n);
  sys->g.setZero(L.n);
  const size_t nl = L.landmarks.size();
  sys->hll.assign(nl, 0.0);
  sys->gl.assign(nl, 0.0);
  sys->couplings.resize(nl);
  for (auto& c : sys->couplings) c.clear();
  sys->cost = 0.0;
  Buffers<2> two_rows;
  Buffers<Eigen::Dynamic> any_rows;
  for (size_t ri = 0; ri < residuals.size(); ++ri) {
    const ResidualTerm& res = residuals[ri];
    const int* code = &L.codes[L.code_begin[ri]];
    bool ok;
    if (L.prior[ri])
      ok = AccumulatePrior(L, *L.prior[ri], res.blocks, code, sys);
    else if (res.cost->num_residuals() == 2)
      ok = LinearizeTerm<2>(L, res, code, &two_rows, sys);
    else
      ok = LinearizeTerm<Eigen::Dynamic>(L, res, code, &any_rows, sys);
    if (!ok) return static_cast<int>(ri);
  }
  return std::isfinite(sys->cost) ? -1 : static_cast<int>(residuals.size()) - 1;
}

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

double Damping(double h) { return std::clamp(h, 1e-6, 1e32); }

void ReduceSystem(const Layout& L, const System& sys, double mu, double min_pivot, Eigen::MatrixXd* S_out,
                  Eigen::VectorXd* rhs_out, std::vector<double>* inv_out) {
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
    if (!(h > min_pivot)) continue;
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

}  // namespace dkvins::backend::linearization
