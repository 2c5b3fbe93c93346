// Options of the visual front-end (feature tracker). Defaults follow common VINS practice
// for 752x480 EuRoC images.
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/option_fields.h"
#include "frontend/descriptor_options.h"
#include "frontend/learned_options.h"

namespace dkvins::frontend {

struct FrontendOptions {
  // Which Tracker MakeTracker() builds: "klt" (optical flow), "orb" | "sift" | "akaze"
  // (OpenCV descriptors, options in `descriptor`), "xfeat" | "aliked" | "disk" (learned, `learned`).
  std::string tracker = "klt";
  // Detection.
  int max_features = 150;        // per (left) image; refilled every frame
  // KLT: new corners are detected only when at least this many of max_features are missing (1:
  // every frame with a gap). The detector scores the whole image whatever the gap (cornerMinEigenVal
  // was a sixth of the front-end's instructions), so refilling a few at a time is the costly way.
  int detect_min_missing = 1;
  double min_distance = 30.0;    // px between features (tracked and new)
  double quality_level = 0.01;   // Shi-Tomasi quality relative to the best corner
  int border_px = 2;             // features closer to the image border are dropped
  // Pyramidal Lucas-Kanade.
  int klt_window = 21;           // px, odd
  int pyramid_levels = 3;        // maxLevel of cv::calcOpticalFlowPyrLK (0 = no pyramid)
  int klt_max_iterations = 30;
  double klt_epsilon = 0.01;     // px, LK termination
  double fb_threshold_px = 0.5;  // forward-backward consistency bound
  // Whose pyramidal LK runs (FollowLk, temporal and stereo): "opencv" (cv::calcOpticalFlowPyrLK)
  // or "own" (lk_core.h: the same algorithm and units, window sums as exact integers, AVX2 where
  // the CPU has it). Both stop at klt_epsilon px / klt_max_iterations and drop a point whose
  // gradient matrix has a smallest eigenvalue under 1e-4 (OpenCV's units) or that leaves the image.
  std::string lk_implementation = "opencv";
  // KLT: run the backward LK of that check (each doubles the LK cost of its stage); off, temporal
  // outliers are left to RANSAC and stereo ones to the epipolar check.
  bool temporal_back_check = true;
  bool stereo_back_check = true;
  // KLT stereo: a track matched on the right in the previous frame starts its right LK at that
  // disparity (moved with the left point) and searches only pyramid levels 0..stereo_seeded_levels
  // (the disparity changes by a few px a frame); where that fails, and for the other points, LK
  // starts at infinite depth on every level. -1: every point from infinite depth, every level.
  int stereo_seeded_levels = -1;
  // Temporal outlier rejection: fundamental-matrix RANSAC on undistorted points mapped to a
  // virtual pinhole with focal length ransac_focal_px (so the threshold is in pixels).
  bool use_ransac = true;
  double ransac_threshold_px = 1.0;
  double ransac_focal_px = 460.0;
  // Features whose ray is more than this off the optical axis are not handed over (fisheye
  // lenses: the estimator's normalized coordinates stretch as 1 / cos^2 towards 90 deg, which
  // inflates their residuals and parallax); 90 takes every ray in front of the camera.
  double max_ray_angle_deg = 90.0;
  // Stereo matching (left -> right LK, right -> left back-check, epipolar check).
  bool stereo = true;
  double epipolar_threshold_px = 1.0;
  // The runner (IMU modes) integrates the gyro between frames and passes the camera rotation
  // to the tracker (Tracker::SetPredictedRotation) as the initial guess of each track. Off by
  // default: KLT stereo_imu, 40 s sim seed 1, ATE easy 0.91 -> 0.84 cm but aggressive
  // 0.77 -> 1.10 cm (the 3-level pyramid already follows ~35 px/frame there).
  bool gyro_prediction = false;
  // Image preprocessing before tracking (image_preprocess.h): optional Gaussian blur, then
  // histogram equalisation. `equalize: false` turns equalisation off whatever `equalization`
  // says (the older key, kept for existing configs); otherwise `equalization` picks the kind.
  bool equalize = true;
  std::string equalization = "clahe";  // none | clahe | global (cv::equalizeHist)
  double clahe_clip_limit = 3.0;
  int clahe_tiles = 8;
  double blur_sigma = 0.0;  // px, Gaussian blur before equalisation (0 = off)
  // Matching front-ends (MatchingTracker: descriptor and learned).
  int match_candidates = 1500;     // keypoints extracted per image and matched (tracks: max_features of them)
  double match_radius_px = 80.0;   // temporal candidates within this radius of the (rotation-)predicted position; 0 = any
  double stereo_band_px = 1.0;     // stereo candidates within this distance of the epipolar line (a wider band
                                   // only adds ratio-test competitors: 2 px gave 30% fewer ORB matches on EuRoC)
  bool skip_ransac_for_learned_matcher = false;  // skip temporal RANSAC when the matcher has geometric_quality()
  // Sub-pixel refinement of matched keypoints by Lucas-Kanade (matching_tracker.cpp): a
  // continued track is moved to where LK finds its previous-frame patch, starting at the
  // matched keypoint, and the right observation to where LK finds the left patch. Keypoints
  // detected independently in each image (every learned or descriptor detector) jitter by a
  // fraction of a pixel, and XFeat's by more; LK over the track removes that. A refinement that
  // fails or moves farther than refine_max_px keeps the detected position.
  bool refine_lk = false;
  int refine_window = 21;          // px, odd: LK window
  double refine_max_px = 4.0;      // largest accepted move from the detected keypoint
  // Matching front-ends between descriptor frames (matching_tracker.cpp): the extractor, descriptor
  // matching and stereo matching run on every describe_interval-th frame only, or sooner when
  // fewer than describe_below_tracked x the tracks of the last descriptor frame are left (relative
  // to what the detector gave: a dark image with few keypoints does not force every frame); in
  // between, the tracks are
  // followed by LK (klt_window, pyramid_levels, fb_threshold_px), temporal and stereo. 1 = every
  // frame (no LK following).
  int describe_interval = 1;
  double describe_below_tracked = 0.0;
  // Equalisation of the images LK follows between descriptor frames: "same" (what the extractor
  // sees, EffectiveEqualization()) or none | clahe | global. The networks want raw images; LK in a
  // dark or flickering image loses tracks that it keeps on an equalised one.
  std::string follow_equalization = "same";
  // Family-specific options (YAML children frontend.descriptor / frontend.learned).
  DescriptorOptions descriptor;
  LearnedOptions learned;

  // The one list of the YAML keys (core/option_fields.h).
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("tracker", &o.tracker);
    v("max_features", &o.max_features);
    v("detect_min_missing", &o.detect_min_missing);
    v("min_distance", &o.min_distance);
    v("quality_level", &o.quality_level);
    v("border_px", &o.border_px);
    v("klt_window", &o.klt_window);
    v("pyramid_levels", &o.pyramid_levels);
    v("klt_max_iterations", &o.klt_max_iterations);
    v("klt_epsilon", &o.klt_epsilon);
    v("fb_threshold_px", &o.fb_threshold_px);
    v("lk_implementation", &o.lk_implementation);
    v("temporal_back_check", &o.temporal_back_check);
    v("stereo_back_check", &o.stereo_back_check);
    v("stereo_seeded_levels", &o.stereo_seeded_levels);
    v("use_ransac", &o.use_ransac);
    v("ransac_threshold_px", &o.ransac_threshold_px);
    v("ransac_focal_px", &o.ransac_focal_px);
    v("max_ray_angle_deg", &o.max_ray_angle_deg);
    v("stereo", &o.stereo);
    v("epipolar_threshold_px", &o.epipolar_threshold_px);
    v("gyro_prediction", &o.gyro_prediction);
    v("equalize", &o.equalize);
    v("clahe_clip_limit", &o.clahe_clip_limit);
    v("clahe_tiles", &o.clahe_tiles);
    v("equalization", &o.equalization);
    v("blur_sigma", &o.blur_sigma);
    v("match_candidates", &o.match_candidates);
    v("match_radius_px", &o.match_radius_px);
    v("stereo_band_px", &o.stereo_band_px);
    v("skip_ransac_for_learned_matcher", &o.skip_ransac_for_learned_matcher);
    v("refine_lk", &o.refine_lk);
    v("refine_window", &o.refine_window);
    v("refine_max_px", &o.refine_max_px);
    v("describe_interval", &o.describe_interval);
    v("describe_below_tracked", &o.describe_below_tracked);
    v("follow_equalization", &o.follow_equalization);
    v.Block("descriptor", &o.descriptor);
    v.Block("learned", &o.learned);
  }

  // "none", "clahe" or "global": what preprocessing applies (equalization, or none when !equalize).
  std::string EffectiveEqualization() const { return equalize ? equalization : "none"; }
  // The same for the LK-followed images ("same" resolved).
  std::string EffectiveFollowEqualization() const {
    return follow_equalization == "same" ? EffectiveEqualization() : follow_equalization;
  }

  std::string Check() const;  // "" when valid
  void Load(const ConfigNode& n);  // unknown keys -> ConfigError
  void Save(YAML::Node& n) const;
  bool operator==(const FrontendOptions& o) const;
};

}  // namespace dkvins::frontend
