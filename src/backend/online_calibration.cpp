#include "backend/online_calibration.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace dkvins::backend {

double SecondAxisRotationDeg(const std::vector<Mat3>& R_W_B) {
  if (R_W_B.size() < 3) return 0.0;
  Mat3 S = Mat3::Zero();
  for (size_t k = 1; k < R_W_B.size(); ++k) {
    const Vec3 phi = so3::Log(Mat3(R_W_B.front().transpose() * R_W_B[k]));
    S += phi * phi.transpose();
  }
  S /= static_cast<double>(R_W_B.size() - 1);
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(S, Eigen::EigenvaluesOnly);
  const double second = std::max(0.0, eig.eigenvalues()(1));  // ascending: (1) is the middle one
  return std::sqrt(second) * 180.0 / M_PI;
}

}  // namespace dkvins::backend
