#include "backend/window_linearization.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

#include "backend/block_kernels.h"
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
// them (row-major) and the tangent Jacobians with R rows and kMaxTangent columns; those past a
// block's tangent size are never read (the loss correction works column by column, so it may run
// over all of them with fixed sizes). Only R = Eigen::Dynamic is used (two rows: TwoRowBuffers).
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

// One residual with R rows (Eigen::Dynamic: the IMU factors and the other rare terms; the
// two-row reprojections take LinearizeTwoRows below). The tangent Jacobian of a block is the first
// `tangent` columns of its ambient one (a pose's PoseManifold::PlusJacobian is [I6; 0]); the loss
// correction is applied to those.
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

// A two-row Jacobian block on its tangent: rows x0 and x1 (the cost function's row-major ambient
// Jacobian, read in place; its columns past `t` are never read).
struct TwoRows {
  double* x0;
  double* x1;
  int t;
};

// out[k] += A0[k] b0 + A1[k] b1 for k < T (T: a fixed tangent size, or 0 for the runtime n):
// J_a^T v for v = (b0, b1), coefficient for coefficient the sum Eigen's lazy product forms
// (first row's product plus the second's, then added), so the result is the same to the bit.
template <int T>
inline void AddTransposeTimes(double* out, const double* A0, const double* A1, double b0, double b1, int n) {
  if constexpr (T == 6) {
    kernels::AddTwoRowTimes6(out, A0, A1, b0, b1);  // the same sums, AVX2 where the CPU has it
  } else if constexpr (T > 0) {  // Eigen's packets (the plain loop is not vectorized: the arrays may alias)
    using V = Eigen::Matrix<double, T, 1>;
    Eigen::Map<V>(out) += Eigen::Map<const V>(A0) * b0 + Eigen::Map<const V>(A1) * b1;
  } else {
    for (int k = 0; k < n; ++k) out[k] += A0[k] * b0 + A1[k] * b1;
  }
}

// H_ab += J_a^T J_b into the column-major H (leading dimension ld) at (oa, ob).
template <int Ta, int Tb>
inline void AddBlockProduct(double* H, Eigen::Index ld, int oa, int ob, const TwoRows& a, const TwoRows& b) {
  if constexpr (Ta == 6 && Tb == 6) {
    kernels::AddTwoRowProduct6x6(H + ob * ld + oa, ld, a.x0, a.x1, b.x0, b.x1);
  } else {
    const int tb = Tb > 0 ? Tb : b.t;
    for (int l = 0; l < tb; ++l)
      AddTransposeTimes<Ta>(H + (ob + l) * ld + oa, a.x0, a.x1, b.x0[l], b.x1[l], a.t);
  }
}

// The loss correction of J (robust_correction.h's CorrectJacobian) on the first t columns, in place.
inline void CorrectTwoRows(const LossCorrection& c, const double r0, const double r1, TwoRows& J) {
  if (c.no_information) {
    for (int k = 0; k < J.t; ++k) J.x0[k] = J.x1[k] = 0.0;
  } else if (c.alpha_over_s != 0.0) {
    for (int k = 0; k < J.t; ++k) {
      const double along_r = c.alpha_over_s * (r0 * J.x0[k] + r1 * J.x1[k]);
      J.x0[k] = c.sqrt_rho1 * (J.x0[k] - along_r * r0);
      J.x1[k] = c.sqrt_rho1 * (J.x1[k] - along_r * r1);
    }
  } else {
    for (int k = 0; k < J.t; ++k) {
      J.x0[k] *= c.sqrt_rho1;
      J.x1[k] *= c.sqrt_rho1;
    }
  }
}

// Scratch of the two-row path: the ambient Jacobians as the cost functions write them.
struct TwoRowBuffers {
  std::vector<std::vector<double>> ambient;
  std::vector<double*> jptr;
  std::vector<TwoRows> rows;
};

// A residual of two rows (the reprojections: most of a window's terms), the same sums as
// LinearizeTerm<2> in the same order, without its copies: the Jacobians are read in the cost
// function's row-major layout, so J_a^T J_b runs along contiguous rows (vectorized), and the
// pose blocks (6 tangent columns) take fixed-size loops. Bit-identical results.
bool LinearizeTwoRows(const Layout& L, const ResidualTerm& res, const int* code, TwoRowBuffers* buf, System* sys) {
  const size_t nb = res.blocks.size();
  const std::vector<int32_t>& sizes = res.cost->parameter_block_sizes();
  if (buf->ambient.size() < nb) {
    buf->ambient.resize(nb);
    buf->jptr.resize(nb);
    buf->rows.resize(nb);
  }
  for (size_t j = 0; j < nb; ++j) {
    buf->jptr[j] = nullptr;
    if (code[j] == kConstant) continue;
    std::vector<double>& a = buf->ambient[j];
    if (a.size() < static_cast<size_t>(2 * sizes[j])) a.resize(static_cast<size_t>(2 * sizes[j]));
    buf->jptr[j] = a.data();
  }
  double r[2];
  if (!res.cost->Evaluate(res.blocks.data(), r, buf->jptr.data()) || !std::isfinite(r[0]) || !std::isfinite(r[1]))
    return false;
  std::vector<TwoRows>& J = buf->rows;
  for (size_t j = 0; j < nb; ++j) {
    if (!buf->jptr[j]) continue;
    J[j] = {buf->jptr[j], buf->jptr[j] + sizes[j], code[j] <= kLandmark ? 1 : L.tangent[code[j]]};
    for (int k = 0; k < J[j].t; ++k)
      if (!std::isfinite(J[j].x0[k]) || !std::isfinite(J[j].x1[k])) return false;
  }
  const double s = r[0] * r[0] + r[1] * r[1];
  sys->cost += 0.5 * LossOf(res, s);
  if (res.loss) {
    const LossCorrection c = CorrectionFor(*res.loss, s);
    for (size_t j = 0; j < nb; ++j)
      if (buf->jptr[j]) CorrectTwoRows(c, r[0], r[1], J[j]);
    if (c.no_information) {
      r[0] = r[1] = 0.0;
    } else {
      r[0] *= c.residual_scale;
      r[1] *= c.residual_scale;
    }
  }
  int landmark = -1;
  size_t jl = 0;
  for (size_t j = 0; j < nb; ++j)
    if (code[j] <= kLandmark) landmark = LandmarkOf(code[j]), jl = j;
  double l0 = 0.0, l1 = 0.0;  // the eliminated block's Jacobian column
  if (landmark >= 0) {
    l0 = J[jl].x0[0];
    l1 = J[jl].x1[0];
    sys->hll[landmark] += l0 * l0 + l1 * l1;
    sys->gl[landmark] += l0 * r[0] + l1 * r[1];
  }
  double* H = sys->H.data();
  const Eigen::Index ld = sys->H.rows();
  for (size_t a = 0; a < nb; ++a) {
    if (code[a] < 0) continue;
    const int oa = L.offset[code[a]], ta = L.tangent[code[a]];
    const TwoRows& Ja = J[a];
    if (ta == 6)
      AddTransposeTimes<6>(sys->g.data() + oa, Ja.x0, Ja.x1, r[0], r[1], 6);
    else
      AddTransposeTimes<0>(sys->g.data() + oa, Ja.x0, Ja.x1, r[0], r[1], ta);
    for (size_t b = 0; b < nb; ++b) {
      if (code[b] < 0) continue;
      const int ob = L.offset[code[b]], tb = L.tangent[code[b]];
      if (ob < oa) continue;  // upper blocks only
      if (ta == 6 && tb == 6)
        AddBlockProduct<6, 6>(H, ld, oa, ob, Ja, J[b]);
      else
        AddBlockProduct<0, 0>(H, ld, oa, ob, Ja, J[b]);
    }
    if (landmark >= 0) {
      double* w = CouplingFor(sys->couplings[landmark], code[a]).w.data();
      if (ta == 6)
        AddTransposeTimes<6>(w, Ja.x0, Ja.x1, l0, l1, 6);
      else
        AddTransposeTimes<0>(w, Ja.x0, Ja.x1, l0, l1, ta);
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
  TwoRowBuffers two_rows;
  Buffers<Eigen::Dynamic> any_rows;
  for (size_t ri = 0; ri < residuals.size(); ++ri) {
    const ResidualTerm& res = residuals[ri];
    const int* code = &L.codes[L.code_begin[ri]];
    bool ok;
    if (L.prior[ri])
      ok = AccumulatePrior(L, *L.prior[ri], res.blocks, code, sys);
    else if (res.cost->num_residuals() == 2)
      ok = LinearizeTwoRows(L, res, code, &two_rows, sys);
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

namespace {

// S(oa + k, ob + l) -= u[k] v[l] over a ta x tb block of the column-major S (leading dimension
// ld); Ta, Tb fixed sizes, or 0 for the runtime ones.
template <int Ta, int Tb>
inline void SubtractOuter(double* S, Eigen::Index ld, int oa, int ob, const double* u, const double* v, int ta,
                          int tb) {
  if constexpr (Ta == 6 && Tb == 6) {
    kernels::SubtractOuter6x6(S + ob * ld + oa, ld, u, v);  // the same products, AVX2 where the CPU has it
  } else {
    const int n = Tb > 0 ? Tb : tb;
    for (int l = 0; l < n; ++l) {
      double* col = S + (ob + l) * ld + oa;
      const double vl = v[l];
      if constexpr (Ta > 0) {
        using V = Eigen::Matrix<double, Ta, 1>;
        Eigen::Map<V>(col) -= vl * Eigen::Map<const V>(u);
      } else {
        for (int k = 0; k < ta; ++k) col[k] -= vl * u[k];
      }
    }
  }
}

}  // namespace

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
      // S_ab -= (w_a / h_ll) w_b^T, the scaled w_a formed once per a (the same products Eigen's
      // outer product forms per pair), column by column (same results).
      Eigen::Matrix<double, kMaxTangent, 1> wa;
      wa.head(ta) = a.w.head(ta) * inv[l];
      for (const System::Coupling& b : cs) {
        const int ob = L.offset[b.state], tb = L.tangent[b.state];
        if (ob < oa) continue;
        if (ta == 6 && tb == 6)
          SubtractOuter<6, 6>(S.data(), S.rows(), oa, ob, wa.data(), b.w.data(), ta, tb);
        else
          SubtractOuter<0, 0>(S.data(), S.rows(), oa, ob, wa.data(), b.w.data(), ta, tb);
      }
    }
  }
  S.triangularView<Eigen::StrictlyLower>() = S.transpose();
}

}  // namespace dkvins::backend::linearization
