#include "backend/state_covariance.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>

#include "backend/estimator.h"
#include "backend/parameter_blocks.h"
#include "core/elapsed.h"
#include "core/error.h"

namespace dkvins::backend {

Vec15 StdDevOf(const Mat15& P) {
  Vec15 s;
  for (int i = 0; i < 15; ++i) s(i) = P(i, i) >= 0 ? std::sqrt(P(i, i)) : std::numeric_limits<double>::quiet_NaN();
  return s;
}

std::optional<Mat15> FrameCovariance(const std::vector<SolverState>& states, const std::vector<ResidualTerm>& residuals,
                                     int pose, int speed_bias) {
  std::vector<int> which{pose};
  if (speed_bias >= 0) which.push_back(speed_bias);
  std::optional<Eigen::MatrixXd> C;
  try {
    C = MarginalCovariance(states, residuals, which);
  } catch (const Error&) {
    return std::nullopt;  // a layout the solver cannot reduce (e.g. a residual on two points)
  }
  if (!C) return std::nullopt;
  const int m = static_cast<int>(C->rows());
  if (m != kPoseTangentSize + (speed_bias >= 0 ? kSpeedBiasSize : 0)) return std::nullopt;
  Mat15 P = Mat15::Constant(std::numeric_limits<double>::quiet_NaN());
  P.topLeftCorner(m, m) = *C;
  return P;
}

void Estimator::UpdateNewestCovariance(const std::vector<SolverState>& states) {
  const auto start = std::chrono::steady_clock::now();
  FrameState& newest = frames_[count_ - 1];
  int pose = -1, sb = -1;
  for (size_t i = 0; i < states.size(); ++i) {
    if (states[i].x == newest.pose) pose = static_cast<int>(i);
    if (states[i].x == newest.sb && UsesImu(options_.mode)) sb = static_cast<int>(i);
  }
  newest_covariance_ = pose >= 0 ? FrameCovariance(states, last_residuals_, pose, sb) : std::nullopt;
  newest_covariance_t_ = newest.t;
  stats_.state_covariance_ms.push_back(MsSince(start));
}

std::optional<Mat15> Estimator::LatestStateCovariance() const {
  if (!initialized() || count_ == 0 || newest_covariance_t_ != frames_[count_ - 1].t) return std::nullopt;
  return newest_covariance_;
}

}  // namespace dkvins::backend
