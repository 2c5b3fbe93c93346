// ORB / SIFT / AKAZE front-ends: OpenCV extractor + brute-force matchers in a MatchingTracker.
#include "core/error.h"
#include "frontend/bf_matcher.h"
#include "frontend/matching_tracker.h"
#include "frontend/opencv_extractors.h"
#include "frontend/tracker_factories.h"

namespace dkvins::frontend {
namespace {

MatchNorm NormFor(const FrontendOptions& o) {
  if (o.tracker == "sift") return MatchNorm::kL2;
  if (o.tracker == "orb" && o.descriptor.orb_wta_k > 2) return MatchNorm::kHamming2;
  return MatchNorm::kHamming;
}

}  // namespace

std::unique_ptr<FeatureExtractor> MakeOpenCvExtractor(const FrontendOptions& options) {
  if (!IsDescriptorTracker(options.tracker))
    throw ConfigError("frontend: '" + options.tracker + "' is not an OpenCV descriptor tracker (orb, sift, akaze)");
  return std::make_unique<OpenCvExtractor>(options.tracker, options.descriptor);
}

std::unique_ptr<Tracker> MakeDescriptorTracker(const FrontendOptions& options, const CameraCalibration& cam0,
                                               const CameraCalibration* cam1) {
  const MatchNorm norm = NormFor(options);
  return std::make_unique<MatchingTracker>(
      options, cam0, cam1, MakeOpenCvExtractor(options),
      std::make_unique<BruteForceMatcher>(options.descriptor.ratio, options.descriptor.cross_check, norm),
      std::make_unique<BruteForceMatcher>(options.descriptor.ratio, options.descriptor.cross_check, norm));
}

}  // namespace dkvins::frontend
