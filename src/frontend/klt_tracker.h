// KLT front-end: Shi-Tomasi corners tracked frame to frame by pyramidal Lucas-Kanade
// (Bouguet's pyramidal LK, cv::calcOpticalFlowPyrLK) with a forward-backward check, temporal
// outliers removed by fundamental-matrix RANSAC, and left->right stereo matching verified by a
// right->left back-check and the calibrated epipolar constraint.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "frontend/epipolar.h"
#include "frontend/image_preprocess.h"
#include "frontend/tracker.h"

namespace dkvins::frontend {

class KltTracker : public Tracker {
 public:
  // cam1 may be null (mono). Throws ConfigError if options.Check() fails.
  KltTracker(const FrontendOptions& options, const CameraCalibration& cam0, const CameraCalibration* cam1);

  FeatureFrame Track(Timestamp t, const cv::Mat& left, const cv::Mat& right) override;
  std::string name() const override { return "klt"; }
  void SetPredictedRotation(const Mat3& R_Ck_Ckm1) override { predicted_R_ = R_Ck_Ckm1; }
  void Reset() override;

  const FrontendOptions& options() const { return opt_; }
  bool stereo() const { return stereo_; }
  // E = [t]x R of T_C1_C0 used by the epipolar check (zero in mono).
  const Mat3& essential() const { return pair_.E_10; }

 private:
  struct Feature {
    FeatureId id = 0;
    cv::Point2f uv;
    Vec2 xy = Vec2::Zero();       // normalized undistorted coordinates in this frame
    Vec2 prev_xy = Vec2::Zero();  // ... in the previous frame (valid when length > 1)
    int length = 1;
    // Right observation minus left one in the last frame that had a stereo match (stereo LK seed).
    bool has_disparity = false;
    cv::Point2f disparity;
  };

  cv::Mat Preprocess(const cv::Mat& img, const Camera& cam, const char* which, Timestamp t) const;
  std::vector<cv::Mat> BuildPyramid(const cv::Mat& img) const;
  // Forward LK prev -> cur with backward check; returns surviving features (uv, xy, length updated).
  // predicted_R: R_Ck_Ckm1 hint for the initial guesses, when given.
  std::vector<Feature> TrackTemporal(const std::vector<cv::Mat>& cur_pyr, const std::optional<Mat3>& predicted_R);
  // Fundamental-matrix RANSAC between previous and current normalized points.
  int RejectWithRansac(std::vector<Feature>* features) const;
  // Drops features too close to longer tracks, then detects new corners up to max_features.
  int EnforceSpacingAndDetect(const cv::Mat& img, std::vector<Feature>* features);
  // Fills the right observations of out->features (index-aligned with *features, whose disparity
  // seeds it and is updated) from the preprocessed right image; returns the number of LK
  // matches rejected by the epipolar check.
  int MatchStereo(const std::vector<cv::Mat>& left_pyr, const cv::Mat& right, std::vector<Feature>* features,
                  FeatureFrame* out) const;

  FrontendOptions opt_;
  Camera cam0_;
  bool stereo_ = false;
  StereoPair pair_;  // stereo_: the right camera
  ImagePreprocessor preprocessor_;  // blur + equalisation, built once
  RayToNormalized to_normalized_;   // pixel -> normalized, within opt_.max_ray_angle_deg
  cv::Mat detect_mask_;             // fisheye: where corners may be detected (ray_angle_mask.h); else empty

  std::vector<cv::Mat> prev_pyr_;
  std::vector<Feature> prev_;  // features of the previous frame
  FeatureId next_id_ = 1;
  std::optional<Mat3> predicted_R_;
};

}  // namespace dkvins::frontend
