// Seeding new Gaussians from a rectified stereo keyframe: SGBM disparity (cv::StereoSGBM),
// back-projected to 3D on a pixel grid where the current map does not explain the image
// (its rendered coverage is low or its rendered intensity is far from the image). Each seed is
// an isotropic Gaussian with the pixel's intensity; its size is the median distance to its grid
// neighbours on the same surface in 3D (their spacing), clamped; seeds with fewer than two such
// neighbours (SGBM outliers, depth edges) are skipped.
#pragma once
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "map/gaussian_set.h"
#include "map/image.h"
#include "map/view.h"

namespace dkvins::map {

struct SeedOptions {
  int grid_step = 3;                // pixels between seeds
  int num_disparities = 64;         // SGBM search range (multiple of 16)
  int block_size = 5;               // SGBM window
  double min_disparity = 1.0;       // px: farther points are not seeded
  double min_depth = 0.2, max_depth = 20.0;  // m
  double coverage_threshold = 0.5;  // seed where rendered coverage is below this ...
  double error_threshold = 0.4;     // ... or |render - image| above this (only large errors: the
                                    // seeds are not optimized yet, small errors are everywhere)
  double initial_opacity = 0.9;     // stereo depth is good: start nearly opaque (3DGS starts at 0.1
                                    // with no depth and 30k iterations to raise it)
  double max_neighbour_ratio = 1.5; // neighbour distance clamped to [0.5, this] x the grid footprint
  double max_relative_depth_step = 0.1;  // neighbours deeper/shallower than this fraction: other surface
  double size_factor = 0.25;        // seed sigma = this x the median neighbour distance (0.5 gave
                                    // 2.6 dB less held out on the simulated room: docs/map.md)
  std::string Check() const;
};

// Disparity in pixels of a rectified 8-bit grey pair (left reference); < 0 where invalid.
cv::Mat StereoDisparity(const cv::Mat& left, const cv::Mat& right, const SeedOptions& options);

struct SeedInput {
  const cv::Mat* disparity = nullptr;  // CV_32F, from StereoDisparity
  const Image* image = nullptr;        // the keyframe's rectified left image
  const Image* rendered = nullptr;     // the current map rendered there (nullptr: empty map)
  const Image* coverage = nullptr;     // its coverage 1 - T (nullptr: empty map)
  Pinhole pinhole;
  double baseline = 0;
  SE3 T_W_C;
  int keyframe = -1;
};

std::vector<Gaussian> SeedFromStereo(const SeedInput& in, const SeedOptions& options);

}  // namespace dkvins::map
