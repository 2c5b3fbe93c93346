// Options of the OpenCV descriptor front-ends (ORB, SIFT, AKAZE) and their brute-force matcher.
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/option_fields.h"

namespace dkvins::frontend {

struct DescriptorOptions {
  // ORB (defaults of the agile-flight study: 1500 features, 1.2, 8 levels, FAST 20, patch 31).
  int orb_features = 1500;
  double orb_scale_factor = 1.2;
  int orb_levels = 8;
  int orb_fast_threshold = 20;
  int orb_patch_size = 31;
  int orb_wta_k = 2;
  // ORB keeps the orb_detect_factor * orb_features best Harris corners of the pyramid, which
  // are then spread over the image down to orb_features (ORB's own best-N clusters on the
  // strongest texture: on EuRoC 1500 corners fall in ~17% of 30 px cells, 6000 in ~50%).
  int orb_detect_factor = 4;
  // SIFT (OpenCV 4.6 cv::SIFT::create defaults). sift_features > 0 caps the keypoints after
  // spreading (the detector itself keeps all, 0 = no own cap: the caller's budget applies).
  int sift_features = 0;
  int sift_octave_layers = 3;
  double sift_contrast_threshold = 0.04;
  double sift_edge_threshold = 10.0;
  double sift_sigma = 1.6;
  // AKAZE (OpenCV 4.6 cv::AKAZE::create defaults: MLDB descriptor, 486 bits).
  double akaze_threshold = 0.001;
  int akaze_octaves = 4;
  int akaze_octave_layers = 4;
  // Keypoint spreading: the image is cut into cells of about this size and the best keypoints
  // of every cell are taken in turn (0 = cell size from the budget).
  int bucket_px = 0;
  // Keypoints closer than this to a stronger one are dropped (duplicates across pyramid levels
  // or orientations make the ratio test reject the true match); 0 = keep all.
  double min_separation_px = 3.0;
  // Matching.
  double ratio = 0.7;       // Lowe ratio test
  bool cross_check = false;

  // The one list of the YAML keys (core/option_fields.h).
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("orb_features", &o.orb_features);
    v("orb_scale_factor", &o.orb_scale_factor);
    v("orb_levels", &o.orb_levels);
    v("orb_fast_threshold", &o.orb_fast_threshold);
    v("orb_patch_size", &o.orb_patch_size);
    v("orb_wta_k", &o.orb_wta_k);
    v("orb_detect_factor", &o.orb_detect_factor);
    v("sift_features", &o.sift_features);
    v("sift_octave_layers", &o.sift_octave_layers);
    v("sift_contrast_threshold", &o.sift_contrast_threshold);
    v("sift_edge_threshold", &o.sift_edge_threshold);
    v("sift_sigma", &o.sift_sigma);
    v("akaze_threshold", &o.akaze_threshold);
    v("akaze_octaves", &o.akaze_octaves);
    v("akaze_octave_layers", &o.akaze_octave_layers);
    v("bucket_px", &o.bucket_px);
    v("min_separation_px", &o.min_separation_px);
    v("ratio", &o.ratio);
    v("cross_check", &o.cross_check);
  }

  std::string Check() const;  // "" when valid
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const DescriptorOptions& o) const;
};

}  // namespace dkvins::frontend
