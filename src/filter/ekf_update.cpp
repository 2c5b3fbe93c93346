#include "filter/ekf_update.h"

#include <cmath>
#include <vector>

#include <Eigen/Dense>

namespace dkvins::filter {
namespace {

// P(a, x) = gamma(a, x) / Gamma(a): series for x < a + 1, continued fraction otherwise.
double RegularizedGammaP(double a, double x) {
  if (x <= 0) return 0;
  const double log_prefix = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 500 && std::abs(term) > 1e-15 * std::abs(sum); ++n) {
      term *= x / (a + n);
      sum += term;
    }
    return sum * std::exp(log_prefix);
  }
  // Lentz's continued fraction for Q(a, x).
  double b = x + 1 - a, c = 1e300, d = 1 / b, h = d;
  for (int i = 1; i < 500; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < 1e-15) break;
  }
  return 1.0 - std::exp(log_prefix) * h;
}

}  // namespace

double ChiSquareQuantile(int dof, double p) {
  double lo = 0, hi = std::max(10.0, 10.0 * dof);
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (RegularizedGammaP(0.5 * dof, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double MahalanobisDistance(const MatX& H, const VecX& r, const MatX& P, double sigma2) {
  MatX S = H * P * H.transpose();
  S.diagonal().array() += sigma2;
  return r.dot(S.ldlt().solve(r));
}

double MahalanobisDistance(const MatX& H, const VecX& r, const Eigen::TriangularView<const MatX, Eigen::Lower>& L,
                           double sigma2) {
  const MatX G = H * L;
  MatX S = MatX::Identity(H.rows(), H.rows()) * sigma2;
  S.selfadjointView<Eigen::Lower>().rankUpdate(G);
  return r.dot(S.selfadjointView<Eigen::Lower>().ldlt().solve(r));
}

double MahalanobisDistanceSparse(const MatX& H, const VecX& r, const MatX& P, double sigma2) {
  std::vector<int> used;
  for (int c = 0; c < H.cols(); ++c)
    if (!H.col(c).isZero(0.0)) used.push_back(c);
  const MatX Hu = H(Eigen::all, used);
  return MahalanobisDistance(Hu, r, MatX(P(used, used)), sigma2);
}

void CompressMeasurement(MatX* H, VecX* r) {
  const int rows = static_cast<int>(H->rows()), cols = static_cast<int>(H->cols());
  if (rows <= cols) return;
  MatX A = MatX::Zero(cols, cols);
  A.selfadjointView<Eigen::Lower>().rankUpdate(H->transpose());
  const VecX b = H->transpose() * (*r);
  CompressNormalEquations(A, b, H, r);
}

void CompressNormalEquations(const MatX& A, const VecX& b, MatX* H, VecX* r) {
  const int cols = static_cast<int>(A.cols());
  // H^T H = P^T L D L^T P (pivoted LDLT: positive semi-definite, the gauge directions give
  // D ~ 0) and H' = D^1/2 L^T P, r' = D^-1/2 L^-1 P H^T r: H'^T H' = H^T H, H'^T r' = H^T r.
  // The same update as Q^T [H r] of a QR (isotropic noise), at a quarter of the flops.
  const Eigen::LDLT<MatX, Eigen::Lower> ldlt(A.selfadjointView<Eigen::Lower>());
  const VecX D = ldlt.vectorD();
  const MatX L = ldlt.matrixL();
  const MatX PtL = ldlt.transpositionsP().transpose() * L;
  VecX y = ldlt.transpositionsP() * b;
  L.triangularView<Eigen::UnitLower>().solveInPlace(y);
  const double eps = 1e-12 * std::max(D.maxCoeff(), 1e-300);
  int n = 0;
  MatX Hc(cols, cols);
  VecX rc(cols);
  for (int i = 0; i < cols; ++i) {
    if (!(D(i) > eps)) continue;
    const double sd = std::sqrt(D(i));
    Hc.row(n) = sd * PtL.col(i).transpose();
    rc(n) = y(i) / sd;
    ++n;
  }
  *H = Hc.topRows(n);
  *r = rc.head(n);
}

VecX JosephUpdate(FilterState* s, const MatX& H, const VecX& r, const VecX& noise_var) {
  const MatX& P = s->P;
  // Only H's columns [first, last] non-zero (feature rows: not the IMU block) take part in
  // P H^T and H P H^T (a contiguous block: no gather).
  Eigen::Index first = 0, last = H.cols() - 1;
  while (first < last && H.col(first).isZero(0.0)) ++first;
  while (last > first && H.col(last).isZero(0.0)) --last;
  const Eigen::Index used = last - first + 1;
  const MatX PHt = P.middleCols(first, used) * H.middleCols(first, used).transpose();
  MatX S = H.middleCols(first, used) * PHt.middleRows(first, used);
  S.diagonal() += noise_var;
  // (I - K H) P (I - K H)^T + K R K^T expanded: P - K (P H^T)^T - (P H^T) K^T + K S K^T, the
  // same for any gain K, in O(n^2 m) instead of the products' O(n^3) (a state with SLAM features
  // is 2-3x larger than the clones alone). X = K (P H^T)^T gives the middle terms as X + X^T.
  // With S = L L^T: W = P H^T L^-T, K = W L^-1 and K S K^T = W W^T (only its lower triangle
  // formed, then mirrored).
  MatX K = PHt, W;
  const Eigen::LLT<MatX, Eigen::Lower> llt(S);
  if (llt.info() == Eigen::Success) {
    llt.matrixU().solveInPlace<Eigen::OnTheRight>(K);
    W = K;
    llt.matrixL().solveInPlace<Eigen::OnTheRight>(K);
  } else {  // S not positive definite to working precision: the semi-definite factorization
    K = S.ldlt().solve(PHt.transpose()).transpose();
    W = K * S;  // K S K^T = (K S) K^T below
  }
  const MatX X = K * PHt.transpose();
  MatX Pn = P - X - X.transpose();
  if (llt.info() == Eigen::Success)
    Pn.triangularView<Eigen::Lower>() += W * W.transpose();
  else
    Pn.triangularView<Eigen::Lower>() += W * K.transpose();
  s->P = Pn.selfadjointView<Eigen::Lower>();
  VecX dx = K * r;
  s->ApplyCorrection(dx);
  return dx;
}

}  // namespace dkvins::filter
