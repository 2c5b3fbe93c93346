#include "backend/state_covariance.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <ceres/covariance.h>
#include <ceres/problem.h>

#include "backend/estimator.h"
#include "backend/parameter_blocks.h"
#include "core/elapsed.h"

namespace dkvins::backend {

Vec15 StdDevOf(const Mat15& P) {
  Vec15 s;
  for (int i = 0; i < 15; ++i) s(i) = P(i, i) >= 0 ? std::sqrt(P(i, i)) : std::numeric_limits<double>::quiet_NaN();
  return s;
}

std::optional<Mat15> FrameCovariance(ceres::Problem* problem, const double* pose, const double* speed_bias) {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.num_threads = 1;  // the numbers do not depend on it; one thread keeps runs single-threaded
  ceres::Covariance covariance(co);
  std::vector<const double*> blocks{pose};
  if (speed_bias) blocks.push_back(speed_bias);
  if (!covariance.Compute(blocks, problem)) return std::nullopt;
  // Tangent-space joint covariance: pose (dp, dtheta) as the pose manifold's tangent, then v, bg, ba.
  const int n = kPoseTangentSize + (speed_bias ? kSpeedBiasSize : 0);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> joint(n, n);
  if (!covariance.GetCovarianceMatrixInTangentSpace(blocks, joint.data())) return std::nullopt;
  Mat15 P = Mat15::Constant(std::numeric_limits<double>::quiet_NaN());
  P.topLeftCorner(n, n) = joint;
  if (!P.topLeftCorner(n, n).allFinite()) return std::nullopt;
  return P;
}

void Estimator::UpdateNewestCovariance(ceres::Problem* problem) {
  const auto start = std::chrono::steady_clock::now();
  FrameState& newest = frames_[count_ - 1];
  newest_covariance_ = FrameCovariance(problem, newest.pose, UsesImu(options_.mode) ? newest.sb : nullptr);
  newest_covariance_t_ = newest.t;
  stats_.state_covariance_ms.push_back(MsSince(start));
}

std::optional<Mat15> Estimator::LatestStateCovariance() const {
  if (!initialized() || count_ == 0 || newest_covariance_t_ != frames_[count_ - 1].t) return std::nullopt;
  return newest_covariance_;
}

}  // namespace dkvins::backend
