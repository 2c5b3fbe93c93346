// Placeholder until the learned front-end lands (issue 4): names the missing piece.
#include "core/error.h"
#include "frontend/tracker_factories.h"

namespace dkvins {

std::unique_ptr<FeatureExtractor> MakeLearnedExtractor(const FrontendOptions& options) {
  throw ConfigError("frontend: tracker '" + options.tracker + "' is not available in this build yet");
}
std::unique_ptr<Tracker> MakeLearnedTracker(const FrontendOptions& options, const CameraCalibration&,
                                               const CameraCalibration*) {
  throw ConfigError("frontend: tracker '" + options.tracker + "' is not available in this build yet");
}

}  // namespace dkvins
