#include "frontend/klt_tracker.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/video/tracking.hpp>

#include "core/error.h"
#include "frontend/epipolar.h"
#include "frontend/image_preprocess.h"
#include "frontend/lk_flow.h"
#include "frontend/masked_corners.h"
#include "frontend/ray_angle_mask.h"
#include "frontend/spacing_grid.h"
#include "frontend/temporal_ransac.h"

namespace dkvins::frontend {

KltTracker::KltTracker(const FrontendOptions& options, const CameraCalibration& cam0, const CameraCalibration* cam1)
    : opt_(options), cam0_(cam0.camera), preprocessor_(options), to_normalized_(options.max_ray_angle_deg) {
  const std::string err = opt_.Check();
  if (!err.empty()) throw ConfigError("KltTracker: frontend options: " + err);
  if (NeedsRayAngleMask(cam0_, opt_.max_ray_angle_deg))
    detect_mask_ = RayAngleMask(cam0_, to_normalized_, opt_.border_px);
  if (cam1 != nullptr && opt_.stereo) {
    stereo_ = true;
    pair_ = StereoPair(cam0, *cam1);
  }
}

void KltTracker::Reset() {
  prev_pyr_.clear();
  prev_.clear();
  predicted_R_.reset();
}

cv::Mat KltTracker::Preprocess(const cv::Mat& img, const Camera& cam, const char* which, Timestamp t) const {
  // Shared checks and preprocessing (blur, equalisation: image_preprocess.h).
  const cv::Mat gray = CheckedGray(img, cam, "KltTracker", which, t);
  return preprocessor_.Apply(gray);
}

std::vector<cv::Mat> KltTracker::BuildPyramid(const cv::Mat& img) const { return BuildLkPyramid(img, opt_); }

std::vector<KltTracker::Feature> KltTracker::TrackTemporal(const std::vector<cv::Mat>& cur_pyr,
                                                           const std::optional<Mat3>& predicted_R) {
  std::vector<Feature> out;
  if (prev_.empty() || prev_pyr_.empty()) return out;
  std::vector<cv::Point2f> p0(prev_.size()), p1(prev_.size());
  for (size_t i = 0; i < prev_.size(); ++i) {
    p0[i] = prev_[i].uv;
    p1[i] = prev_[i].uv;
    if (predicted_R) ProjectRotated(*predicted_R, prev_[i].xy, cam0_, &p1[i]);  // the initial guess for LK
  }
  const std::vector<char> ok = FollowLk(prev_pyr_, cur_pyr, p0, &p1, opt_, opt_.temporal_back_check);
  for (size_t i = 0; i < prev_.size(); ++i) {
    if (!ok[i] || !InsideBorder(p1[i], cam0_, opt_.border_px)) continue;
    Feature f = prev_[i];
    f.prev_xy = f.xy;
    f.uv = p1[i];
    if (!to_normalized_(cam0_, ToVec(f.uv), &f.xy)) continue;
    f.length += 1;
    out.push_back(f);
  }
  return out;
}

int KltTracker::RejectWithRansac(std::vector<Feature>* after) const {
  if (!opt_.use_ransac || after->size() < 8) return 0;
  std::vector<Vec2> x0, x1;
  for (const Feature& ft : *after) {
    x0.push_back(ft.prev_xy);
    x1.push_back(ft.xy);
  }
  const std::vector<char> inlier = FundamentalInliers(x0, x1, cv::Size(cam0_.width(), cam0_.height()), opt_);
  std::vector<Feature> kept;
  kept.reserve(after->size());
  for (size_t i = 0; i < after->size(); ++i)
    if (inlier[i]) kept.push_back((*after)[i]);
  const int rejected = static_cast<int>(after->size() - kept.size());
  *after = std::move(kept);
  return rejected;
}

int KltTracker::EnforceSpacingAndDetect(const cv::Mat& img, std::vector<Feature>* features) {
  // Longer tracks first: they win the space (ties: older id first, deterministic).
  std::stable_sort(features->begin(), features->end(), [](const Feature& a, const Feature& b) {
    return a.length != b.length ? a.length > b.length : a.id < b.id;
  });
  SpacingGrid grid(opt_.min_distance);
  std::vector<Feature> kept;
  kept.reserve(features->size());
  for (const Feature& f : *features) {
    if (static_cast<int>(kept.size()) >= opt_.max_features) break;
    if (!grid.Free(f.uv)) continue;
    grid.Add(f.uv);
    kept.push_back(f);
  }
  *features = std::move(kept);

  const int need = opt_.max_features - static_cast<int>(features->size());
  if (need <= 0 || need < opt_.detect_min_missing) return 0;
  // The detector's mask (only on frames that detect): inside the border, away from the kept tracks.
  cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(0));
  const int b = opt_.border_px;
  if (detect_mask_.size() == img.size())
    detect_mask_.copyTo(mask);
  else if (img.cols > 2 * b && img.rows > 2 * b)
    mask(cv::Rect(b, b, img.cols - 2 * b, img.rows - 2 * b)).setTo(cv::Scalar(255));
  const int radius = static_cast<int>(std::ceil(opt_.min_distance));
  if (radius > 0)
    for (const Feature& f : *features)
      cv::circle(mask, cv::Point(cvRound(f.uv.x), cvRound(f.uv.y)), radius, cv::Scalar(0), cv::FILLED);
  // cv::goodFeaturesToTrack's corners, scored only where the mask leaves room (masked_corners.h).
  const std::vector<cv::Point2f> corners = GoodFeaturesInMask(img, mask, need, opt_.quality_level, opt_.min_distance);
  int added = 0;
  for (const cv::Point2f& c : corners) {
    if (!InsideBorder(c, cam0_, opt_.border_px) || !grid.Free(c)) continue;
    Feature f;
    f.uv = c;
    if (!to_normalized_(cam0_, ToVec(c), &f.xy)) continue;
    f.id = next_id_++;
    f.length = 1;
    grid.Add(c);
    features->push_back(f);
    ++added;
  }
  return added;
}

int KltTracker::MatchStereo(const std::vector<cv::Mat>& left_pyr, const cv::Mat& right, std::vector<Feature>* features,
                            FeatureFrame* out) const {
  if (out->features.empty()) return 0;
  // LK tracks from the right image only for the backward check.
  const std::vector<cv::Mat> right_pyr =
      BuildLkPyramid(right, opt_, opt_.stereo_back_check ? LkPyramid::kWithDerivatives : LkPyramid::kImagesOnly);
  const size_t n = out->features.size();
  std::vector<cv::Point2f> pl(n), pr(n), seed(n);
  std::vector<char> has_seed(n, 0);
  for (size_t i = 0; i < n; ++i) {
    pl[i] = cv::Point2f(static_cast<float>(out->features[i].uv0.x()), static_cast<float>(out->features[i].uv0.y()));
    // Where the point would appear at infinite depth (the inter-camera rotation and the
    // different intrinsics applied); the true match lies at a disparity from there.
    pr[i] = pl[i];
    ProjectRotated(pair_.R_10, out->features[i].xy0, pair_.cam1, &pr[i]);
    // A track matched in the previous frame: its disparity, moved with the left point.
    const Feature& f = (*features)[i];
    has_seed[i] = opt_.stereo_seeded_levels >= 0 && f.has_disparity;
    if (has_seed[i]) seed[i] = pl[i] + f.disparity;
  }
  const std::vector<char> ok =
      FollowLkSeeded(left_pyr, right_pyr, pl, seed, has_seed, &pr, opt_, opt_.stereo_back_check, opt_.stereo_seeded_levels);
  int rejected = 0;
  for (size_t i = 0; i < n; ++i) {
    Feature& ft = (*features)[i];
    ft.has_disparity = false;
    if (!ok[i] || !InsideBorder(pr[i], pair_.cam1, opt_.border_px)) continue;
    TrackedFeature& f = out->features[i];
    Vec2 xy1;
    if (!to_normalized_(pair_.cam1, ToVec(pr[i]), &xy1)) continue;
    if (pair_.EpipolarDistancePx(f.xy0, xy1) > opt_.epipolar_threshold_px) {
      ++rejected;
      continue;
    }
    f.has_right = true;
    f.uv1 = ToVec(pr[i]);
    f.xy1 = xy1;
    ft.has_disparity = true;
    ft.disparity = pr[i] - pl[i];
  }
  return rejected;
}

FeatureFrame KltTracker::Track(Timestamp t, const cv::Mat& left, const cv::Mat& right) {
  FeatureFrame out;
  out.t = t;
  // The hint is for this call only, also when the images below are rejected.
  const std::optional<Mat3> hint = std::exchange(predicted_R_, std::nullopt);
  const cv::Mat img = Preprocess(left, cam0_, "left", t);
  const bool use_right = stereo_ && !right.empty();
  const cv::Mat right_img = use_right ? Preprocess(right, pair_.cam1, "right", t) : cv::Mat();
  std::vector<cv::Mat> pyr = BuildPyramid(img);

  std::vector<Feature> features = TrackTemporal(pyr, hint);
  out.num_rejected_ransac = RejectWithRansac(&features);
  out.num_new = EnforceSpacingAndDetect(img, &features);

  out.features.reserve(features.size());
  for (const Feature& f : features) {
    TrackedFeature tf;
    tf.id = f.id;
    tf.uv0 = ToVec(f.uv);
    tf.xy0 = f.xy;
    tf.track_length = f.length;
    out.features.push_back(tf);
  }
  if (use_right) out.num_rejected_epipolar = MatchStereo(pyr, right_img, &features, &out);

  prev_pyr_ = std::move(pyr);
  prev_ = std::move(features);
  return out;
}

}  // namespace dkvins::frontend
