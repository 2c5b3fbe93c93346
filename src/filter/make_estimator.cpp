#include "filter/make_estimator.h"

#include "backend/estimator.h"
#include "filter/msckf.h"

namespace dkvins::filter {

std::unique_ptr<backend::VioEstimator> MakeVioEstimator(const backend::EstimatorOptions& options,
                                                        const MsckfOptions& msckf,
                                                        const std::vector<CameraCalibration>& cameras,
                                                        const ImuNoise& imu_noise) {
  if (options.type == backend::kMsckfType) return std::make_unique<Msckf>(options, msckf, cameras, imu_noise);
  return std::make_unique<backend::Estimator>(options, cameras, imu_noise);
}

}  // namespace dkvins::filter
