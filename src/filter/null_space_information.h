// A feature's null-space rows (ProjectOutFeature) used without forming them: their chi-square
// gate and their normal equations, from the rows before the projection, which are block-sparse
// (each observation sees one clone and perhaps one camera's extrinsics).
//
// With Q = [Q1 Q2] the Householder QR of H_f (Q1: its column space, Q2: the left null space),
// the projected rows are H0 = Q2^T H_x, r0 = Q2^T r, and since Q2 Q2^T = I - Q1 Q1^T:
//   H0^T H0 = H_x^T H_x - C^T C,  H0^T r0 = H_x^T r - C^T (Q1^T r),  C = Q1^T H_x (3 rows),
// and for Q2 spanning the complement of H_f's columns (S SPD),
//   Q2 (Q2^T S Q2)^-1 Q2^T = S^-1 - S^-1 H_f (H_f^T S^-1 H_f)^-1 H_f^T S^-1,
// so the gate r0^T (H0 P H0^T + s2 I)^-1 r0 = r^T S^-1 r - g^T M^-1 g with S = H_x P H_x^T + s2 I,
// g = H_f^T S^-1 r, M = H_f^T S^-1 H_f. Both only touch the non-zero entries of H_x: on a full
// stereo window (15 clones, 60 rows, 90 columns) about a fifth of the flops of the dense
// projection, gate and stacked compression (callgrind on rendered `easy`, docs/msckf.md).
#pragma once
#include <vector>

#include "filter/feature_measurement.h"

namespace dkvins::filter {

struct SparseFeatureRows {
  std::vector<int> cols;  // state columns where H_x has a non-zero entry, ascending
  MatX H;                 // rows x cols.size(): H_x on them
  MatX H_f;               // rows x 3
  VecX r;
  MatX Q1;                // rows x 3: orthonormal basis of H_f's column space
  // Row i's non-zero entries of H: local columns nz[nz_start[i]] .. nz[nz_start[i + 1] - 1].
  std::vector<int> nz_start, nz;
};

// From a feature's rows before the projection (LinearizeFeature, whitened, held columns zeroed).
SparseFeatureRows MakeSparseFeatureRows(const FeatureLinearization& f);

// The Mahalanobis distance of the feature's null-space rows with noise sigma2 I (rows - 3 dof),
// P the whole state's covariance.
double NullSpaceMahalanobis(const SparseFeatureRows& f, const MatX& P, double sigma2);

// A += H0^T H0 (lower triangle only), b += H0^T r0 over the columns index_of[state column]
// (every non-zero column of the feature must have one).
void AddNullSpaceInformation(const SparseFeatureRows& f, const std::vector<int>& index_of, MatX* A, VecX* b);

}  // namespace dkvins::filter
