#include "filter/null_space_information.h"

#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/QR>

namespace dkvins::filter {

SparseFeatureRows MakeSparseFeatureRows(const FeatureLinearization& f) {
  SparseFeatureRows s;
  const auto rows = f.H_x.rows();
  for (Eigen::Index c = 0; c < f.H_x.cols(); ++c)
    if (!f.H_x.col(c).isZero(0.0)) s.cols.push_back(static_cast<int>(c));
  s.H = f.H_x(Eigen::all, s.cols);
  s.H_f = f.H_f;
  s.r = f.r;
  const Eigen::HouseholderQR<MatX> qr(f.H_f);
  s.Q1 = qr.householderQ() * MatX::Identity(rows, 3);
  s.nz_start.reserve(static_cast<size_t>(rows) + 1);
  for (Eigen::Index i = 0; i < rows; ++i) {
    s.nz_start.push_back(static_cast<int>(s.nz.size()));
    for (Eigen::Index a = 0; a < s.H.cols(); ++a)
      if (s.H(i, a) != 0.0) s.nz.push_back(static_cast<int>(a));
  }
  s.nz_start.push_back(static_cast<int>(s.nz.size()));
  return s;
}

double NullSpaceMahalanobis(const SparseFeatureRows& f, const MatX& P, double sigma2) {
  const auto m = f.H.rows();
  // Row i's non-zero entries as (state column, value).
  std::vector<int> col(f.nz.size());
  std::vector<double> val(f.nz.size());
  for (Eigen::Index i = 0; i < m; ++i)
    for (int k = f.nz_start[i]; k < f.nz_start[i + 1]; ++k) {
      col[k] = f.cols[f.nz[k]];
      val[k] = f.H(i, f.nz[k]);
    }
  // T = P H^T on the rows [first, last] of the feature's columns (P's contiguous column
  // segments: no gather), then the lower triangle of S = H T + sigma2 I.
  const int first = f.cols.empty() ? 0 : f.cols.front();
  const int len = f.cols.empty() ? 0 : f.cols.back() - first + 1;
  MatX T = MatX::Zero(len, m);
  for (Eigen::Index i = 0; i < m; ++i)
    for (int k = f.nz_start[i]; k < f.nz_start[i + 1]; ++k)
      T.col(i).noalias() += val[k] * P.col(col[k]).segment(first, len);
  for (int& c : col) c -= first;
  MatX S(m, m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double* t = T.col(i).data();
    for (Eigen::Index j = i; j < m; ++j) {
      double sum = 0;
      for (int k = f.nz_start[j]; k < f.nz_start[j + 1]; ++k) sum += val[k] * t[col[k]];
      S(j, i) = sum;
    }
  }
  S.diagonal().array() += sigma2;
  MatX rhs(m, 4);
  rhs << f.r, f.H_f;
  const Eigen::LLT<MatX, Eigen::Lower> llt(S);
  const MatX X = llt.info() == Eigen::Success ? MatX(llt.solve(rhs))
                                              : MatX(S.selfadjointView<Eigen::Lower>().ldlt().solve(rhs));
  const Vec3 g = f.H_f.transpose() * X.col(0);
  const Mat3 M = f.H_f.transpose() * X.rightCols<3>();
  return f.r.dot(X.col(0)) - g.dot(M.ldlt().solve(g));
}

void AddNullSpaceInformation(const SparseFeatureRows& f, const std::vector<int>& index_of, MatX* A, VecX* b) {
  const auto m = f.H.rows(), u = f.H.cols();
  Eigen::Matrix<double, 3, Eigen::Dynamic> C = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, u);
  std::vector<int> at(static_cast<size_t>(u));
  for (Eigen::Index a = 0; a < u; ++a) {
    at[a] = index_of[static_cast<size_t>(f.cols[a])];
    if (at[a] < 0) throw std::logic_error("AddNullSpaceInformation: a feature row is non-zero outside the given columns");
  }
  // H^T H and H^T r, row by row over the non-zero entries (cols ascending: a >= c is the lower triangle).
  for (Eigen::Index i = 0; i < m; ++i)
    for (int k = f.nz_start[i]; k < f.nz_start[i + 1]; ++k) {
      const int a = f.nz[k];
      const double h = f.H(i, a);
      C.col(a) += h * f.Q1.row(i).transpose();
      (*b)(at[a]) += h * f.r(i);
      for (int l = f.nz_start[i]; l <= k; ++l) (*A)(at[a], at[f.nz[l]]) += h * f.H(i, f.nz[l]);
    }
  // Minus the part that sees the point: C^T C, C^T Q1^T r.
  const Vec3 cr = f.Q1.transpose() * f.r;
  for (Eigen::Index a = 0; a < u; ++a) {
    (*b)(at[a]) -= C.col(a).dot(cr);
    for (Eigen::Index c = 0; c <= a; ++c) (*A)(at[a], at[c]) -= C.col(a).dot(C.col(c));
  }
}

}  // namespace dkvins::filter
