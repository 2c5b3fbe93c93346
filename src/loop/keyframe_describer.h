// Binary descriptors of a keyframe for loop closure.
//   - KLT front-end ("klt"): 256-bit ORB descriptors (cv::ORB::compute, orientation 0, i.e.
//     steered-less BRIEF as VINS-Fusion uses) at the tracked corners plus up to
//     extra_fast_corners strongest FAST corners of the image;
//   - descriptor / learned front-ends: the FeatureExtractor of the front-end
//     (MakeFeatureExtractor), float descriptors binarized with BinarizeDescriptors. With
//     reuse_frontend_features the run hands the describer the front-end's own extraction of the
//     keyframe image (Tracker::LastLeftFeatures) instead of running the extractor again; its
//     track_ids say which tracked feature each keypoint is. A keyframe extracted here (no
//     front-end features for that image) associates each tracked feature with the nearest
//     keypoint within associate_radius_px.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/feature_frame.h"
#include "frontend/feature_extractor.h"
#include "frontend/frontend_options.h"
#include "loop/binary_descriptor.h"

namespace dkvins::loop {

struct KeyframeDescriberOptions {
  int extra_fast_corners = 500;      // KLT: FAST corners added to the tracked ones
  int fast_threshold = 20;           // KLT: cv::FAST threshold
  int max_extracted_features = 1000; // extractor path: features per keyframe
  double associate_radius_px = 2.0;  // extractor path, extracted here: tracked feature <-> keypoint
  // Extractor path: describe keyframes with the front-end's features of the image (no second
  // network run; the vocabulary must be built the same way, `dkvins vocab build` does).
  bool reuse_frontend_features = true;
  std::string Check() const;         // "" when valid
};

struct KeyframeDescriptors {
  std::vector<cv::KeyPoint> keypoints;  // raw image pixels, index-aligned with descriptors
  DescriptorSet descriptors;
  // Per keypoint: index into the `tracked` vector given to Describe, or -1 (extra corner).
  std::vector<int> tracked_index;
  // Per keypoint: id of the tracked feature, meaningful where tracked_index >= 0.
  std::vector<FeatureId> feature_ids;
  int NumTracked() const;
  std::size_t size() const { return keypoints.size(); }
};

class KeyframeDescriber {
 public:
  // frontend.tracker "klt" -> ORB at corners; any other name -> MakeFeatureExtractor(frontend)
  // (ConfigError when it is not available). Throws ConfigError for bad options.
  KeyframeDescriber(const frontend::FrontendOptions& frontend, const KeyframeDescriberOptions& options = {});
  // Uses the given extractor (not owned elsewhere) instead of MakeFeatureExtractor.
  KeyframeDescriber(std::unique_ptr<frontend::FeatureExtractor> extractor, const KeyframeDescriberOptions& options = {});
  ~KeyframeDescriber();

  // gray: 8-bit single-channel keyframe image (cam0, raw); tracked: its tracked features (uv0
  // is used). KLT path: tracked features closer than 19 px to the border are dropped (their
  // ORB patch would leave the image).
  // DataError for a bad image. features: the front-end's extraction of this image (keypoints and
  // descriptors, tracked features among them); used instead of extracting (extractor path only).
  KeyframeDescriptors Describe(const cv::Mat& gray, const std::vector<TrackedFeature>& tracked = {},
                               const frontend::ExtractedFeatures* features = nullptr) const;

  // "orb" (KLT path) or the extractor's name.
  std::string name() const;
  int descriptor_bits_hint() const;  // 256 for ORB, 0 when unknown before the first image
  bool uses_extractor() const { return extractor_ != nullptr; }  // not the KLT/ORB path

 private:
  KeyframeDescriberOptions options_;
  std::unique_ptr<frontend::FeatureExtractor> extractor_;  // null: KLT/ORB path
};

}  // namespace dkvins::loop
