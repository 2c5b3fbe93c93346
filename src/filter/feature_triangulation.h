// Triangulation of one feature over the cloned camera poses: a linear (midpoint least-squares)
// guess, refined by Gauss-Newton on the inverse-depth parameters (alpha, beta, rho) in the first
// observing camera: p_A = (alpha, beta, 1) / rho. Residuals are normalized image coordinates.
#pragma once
#include <vector>

#include "core/lie.h"
#include "core/types.h"

namespace dkvins::filter {

struct TriangulationOptions {
  double min_depth_m = 0.1;
  double max_depth_m = 50.0;
  double min_angle_deg = 0.5;     // largest angle between two of the rays
  double max_rms = 3.0 / 460.0;   // reprojection RMS, normalized units
  int max_iterations = 10;
};

struct Triangulation {
  bool ok = false;
  Vec3 p_W = Vec3::Zero();
  double rms = 0;          // reprojection RMS, normalized units
  const char* why = "";    // failure reason
  bool low_parallax = false;  // failed only because the rays are too parallel (may work later)
};

// T_W_C[i]: camera pose of observation i, xy[i]: its normalized coordinates (same length, >= 2).
Triangulation TriangulateFeature(const std::vector<SE3>& T_W_C, const std::vector<Vec2>& xy,
                                 const TriangulationOptions& o);

}  // namespace dkvins::filter
