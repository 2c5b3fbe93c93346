// The EKF update of the filter: chi-square gating, QR compression of a tall stacked Jacobian
// (Mourikis & Roumeliotis 2007, eq. 26) and the Joseph-form covariance update.
#pragma once
#include <Eigen/Cholesky>

#include "filter/filter_state.h"

namespace dkvins::filter {

// Quantile of the chi-square distribution with `dof` degrees of freedom at probability p
// (bisection on the regularized lower incomplete gamma function).
double ChiSquareQuantile(int dof, double p);

// Mahalanobis distance r^T (H P H^T + sigma2 I)^-1 r.
double MahalanobisDistance(const MatX& H, const VecX& r, const MatX& P, double sigma2);
// The same with P = L L^T given (L lower triangular): H P H^T = (H L)(H L)^T, half the work.
double MahalanobisDistance(const MatX& H, const VecX& r, const Eigen::TriangularView<const MatX, Eigen::Lower>& L,
                           double sigma2);

// The same for an H with few non-zero columns (a SLAM feature's observation): only those
// rows/columns of P are read.
double MahalanobisDistanceSparse(const MatX& H, const VecX& r, const MatX& P, double sigma2);

// When H has more rows than columns, replaces H, r by at most cols rows with the same normal
// equations (H'^T H' = H^T H, H'^T r' = H^T r): for isotropic noise the same update as the QR
// compression Q^T [H r] of Mourikis & Roumeliotis (eq. 26), from a pivoted LDLT of H^T H.
void CompressMeasurement(MatX* H, VecX* r);
// The same from the normal equations A = H^T H (lower triangle read) and b = H^T r: at most
// A.cols() rows H, r with H^T H = A, H^T r = b (for a positive semi-definite A).
void CompressNormalEquations(const MatX& A, const VecX& b, MatX* H, VecX* r);

// x += K r, P = (I - K H) P (I - K H)^T + K R K^T with R = diag(noise_var) (expanded, O(n^2 m)).
// Returns K r.
VecX JosephUpdate(FilterState* s, const MatX& H, const VecX& r, const VecX& noise_var);

}  // namespace dkvins::filter
