// Small helpers shared by the filter's Jacobian tests: a stereo rig, right perturbations of a pose
// and random symmetric positive-definite matrices.
#pragma once
#include <random>

#include "core/lie.h"
#include "core/types.h"

namespace dkvins::filter::test_math {

// Camera 0 looks along body x (z ~ body x), camera 1 sits 11 cm to its right.
inline const SE3 kT_B_C0(Mat3(so3::Exp(Vec3(0.05, M_PI / 2, -0.03))), Vec3(0.02, -0.01, 0.03));
inline const SE3 kT_B_C1 = kT_B_C0 * SE3(Quat::Identity(), Vec3(0.11, 0.002, -0.001));

// T with its rotation perturbed on the right by Exp(dth) and its translation moved by dp.
inline SE3 PerturbRight(const SE3& T, const Vec3& dth, const Vec3& dp) {
  return SE3(Mat3(T.R() * so3::Exp(dth)), Vec3(T.t() + dp));
}

// A rows x cols matrix of standard normal draws, in storage (column-major) order.
inline MatX RandomGaussian(int rows, int cols, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  MatX A(rows, cols);
  for (int i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
  return A;
}

// A A^T + I for a Gaussian A: well conditioned.
inline MatX RandomSpd(int n, std::mt19937& rng) {
  const MatX A = RandomGaussian(n, n, rng);
  return A * A.transpose() + MatX::Identity(n, n);
}

}  // namespace dkvins::filter::test_math
