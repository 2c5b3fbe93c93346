#include "frontend/tracker.h"

#include "core/error.h"
#include "frontend/descriptor_matcher.h"
#include "frontend/feature_extractor.h"
#include "frontend/klt_tracker.h"
#include "frontend/tracker_factories.h"

namespace dkvins::frontend {

Tracker::~Tracker() = default;
FeatureExtractor::~FeatureExtractor() = default;
DescriptorMatcher::~DescriptorMatcher() = default;

bool IsDescriptorTracker(const std::string& name) { return name == "orb" || name == "sift" || name == "akaze"; }
bool IsLearnedTracker(const std::string& name) { return name == "xfeat" || name == "aliked" || name == "disk"; }

std::unique_ptr<Tracker> MakeTracker(const FrontendOptions& options, const CameraCalibration& cam0,
                                     const CameraCalibration* cam1) {
  const std::string err = options.Check();
  if (!err.empty()) throw ConfigError("frontend options: " + err);
  if (options.tracker == "klt") return std::make_unique<KltTracker>(options, cam0, cam1);
  if (IsDescriptorTracker(options.tracker)) return MakeDescriptorTracker(options, cam0, cam1);
  if (IsLearnedTracker(options.tracker)) return MakeLearnedTracker(options, cam0, cam1);
  throw ConfigError("frontend options: unknown tracker '" + options.tracker + "'");
}

std::unique_ptr<FeatureExtractor> MakeFeatureExtractor(const FrontendOptions& options) {
  const std::string err = options.Check();
  if (!err.empty()) throw ConfigError("frontend options: " + err);
  if (IsDescriptorTracker(options.tracker)) return MakeOpenCvExtractor(options);
  if (IsLearnedTracker(options.tracker)) return MakeLearnedExtractor(options);
  throw ConfigError("frontend options: tracker '" + options.tracker + "' has no feature extractor");
}

}  // namespace dkvins::frontend
