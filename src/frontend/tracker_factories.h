// Factories of the front-end families, called by MakeTracker / MakeFeatureExtractor
// (tracker.cpp). Each family implements its own in its own files.
#pragma once
#include <memory>

#include "camera/camera.h"
#include "frontend/feature_extractor.h"
#include "frontend/frontend_options.h"
#include "frontend/tracker.h"

namespace dkvins::frontend {

// options.tracker in {"orb", "sift", "akaze"} (descriptor_tracker_factory.cpp).
std::unique_ptr<FeatureExtractor> MakeOpenCvExtractor(const FrontendOptions& options);
std::unique_ptr<Tracker> MakeDescriptorTracker(const FrontendOptions& options, const CameraCalibration& cam0,
                                               const CameraCalibration* cam1);

// options.tracker in {"xfeat", "aliked", "disk"} (learned_tracker_factory.cpp).
std::unique_ptr<FeatureExtractor> MakeLearnedExtractor(const FrontendOptions& options);
std::unique_ptr<Tracker> MakeLearnedTracker(const FrontendOptions& options, const CameraCalibration& cam0,
                                            const CameraCalibration* cam1);

bool IsDescriptorTracker(const std::string& name);  // orb, sift, akaze
bool IsLearnedTracker(const std::string& name);     // xfeat, aliked, disk

}  // namespace dkvins::frontend
