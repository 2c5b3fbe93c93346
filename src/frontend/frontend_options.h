// Options of the visual front-end (feature tracker). Defaults follow common VINS practice
// for 752x480 EuRoC images.
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "frontend/descriptor_options.h"
#include "frontend/learned_options.h"

namespace dkvins {

struct FrontendOptions {
  // Which Tracker MakeTracker() builds: "klt" (optical flow), "orb" | "sift" | "akaze"
  // (OpenCV descriptors, options in `descriptor`), "xfeat" | "aliked" | "disk" (learned, `learned`).
  std::string tracker = "klt";
  // Detection.
  int max_features = 150;        // per (left) image; refilled every frame
  double min_distance = 30.0;    // px between features (tracked and new)
  double quality_level = 0.01;   // Shi-Tomasi quality relative to the best corner
  int border_px = 2;             // features closer to the image border are dropped
  // Pyramidal Lucas-Kanade.
  int klt_window = 21;           // px, odd
  int pyramid_levels = 3;        // maxLevel of cv::calcOpticalFlowPyrLK (0 = no pyramid)
  int klt_max_iterations = 30;
  double klt_epsilon = 0.01;     // px, LK termination
  double fb_threshold_px = 0.5;  // forward-backward consistency bound
  // Temporal outlier rejection: fundamental-matrix RANSAC on undistorted points mapped to a
  // virtual pinhole with focal length ransac_focal_px (so the threshold is in pixels).
  bool use_ransac = true;
  double ransac_threshold_px = 1.0;
  double ransac_focal_px = 460.0;
  // Stereo matching (left -> right LK, right -> left back-check, epipolar check).
  bool stereo = true;
  double epipolar_threshold_px = 1.0;
  // Contrast equalisation (CLAHE) before tracking.
  bool equalize = true;
  double clahe_clip_limit = 3.0;
  int clahe_tiles = 8;
  // Family-specific options (YAML children frontend.descriptor / frontend.learned).
  DescriptorOptions descriptor;
  LearnedOptions learned;

  std::string Check() const;  // "" when valid
  void Load(const ConfigNode& n);  // unknown keys -> ConfigError
  void Save(YAML::Node& n) const;
  bool operator==(const FrontendOptions& o) const;
};

}  // namespace dkvins
