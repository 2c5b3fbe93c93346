// Tracker built from a FeatureExtractor and DescriptorMatchers: detect + describe every frame,
// match to the previous frame (tracks keep their ids), fundamental-matrix RANSAC on temporal
// matches, left->right matching verified by the calibrated epipolar check (< 1 px).
// Used by the ORB/SIFT/AKAZE and the learned (XFeat/ALIKED/DISK, NN or LightGlue) front-ends.
#pragma once
#include <memory>
#include <string>

#include "frontend/descriptor_matcher.h"
#include "frontend/feature_extractor.h"
#include "frontend/tracker.h"

namespace dkvins::frontend {

class MatchingTracker : public Tracker {
 public:
  // cam1 may be null (mono). temporal and stereo matchers may be different objects.
  MatchingTracker(const FrontendOptions& options, const CameraCalibration& cam0, const CameraCalibration* cam1,
                  std::unique_ptr<FeatureExtractor> extractor, std::unique_ptr<DescriptorMatcher> temporal_matcher,
                  std::unique_ptr<DescriptorMatcher> stereo_matcher);
  ~MatchingTracker() override;

  FeatureFrame Track(Timestamp t, const cv::Mat& left, const cv::Mat& right) override;
  std::string name() const override;
  // Gates the next frame's temporal candidates around the rotation-predicted positions.
  void SetPredictedRotation(const Mat3& R_Ck_Ckm1) override;
  void Reset() override;

  // Features extracted from the last left image (all of them, tracked or not; tracked ones at
  // their output, possibly LK-refined, positions).
  const ExtractedFeatures& last_left() const;
  std::shared_ptr<const ExtractedFeatures> LastLeftFeatures() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dkvins::frontend
