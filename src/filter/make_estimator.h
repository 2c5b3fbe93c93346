// The back-end a config asks for: estimator.type sliding_window (backend::Estimator) or msckf.
#pragma once
#include <memory>
#include <vector>

#include "backend/estimator_options.h"
#include "backend/vio_estimator.h"
#include "camera/camera.h"
#include "filter/msckf_options.h"

namespace dkvins::filter {

std::unique_ptr<backend::VioEstimator> MakeVioEstimator(const backend::EstimatorOptions& options,
                                                        const MsckfOptions& msckf,
                                                        const std::vector<CameraCalibration>& cameras,
                                                        const ImuNoise& imu_noise);

}  // namespace dkvins::filter
