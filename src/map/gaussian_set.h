// A set of 3D Gaussians (Kerbl et al. 2023, "3D Gaussian Splatting", Sec. 4), the map's state.
//
// Each Gaussian is one flat parameter vector (so the optimizer and the gradient have the same
// layout):  mean (3, world frame) | log scale (3) | rotation quaternion (w, x, y, z, not
// necessarily unit: it is normalized where used) | opacity logit (1) | colour (3, SH degree 0:
// the displayed intensity in [0, 1] per channel; grey sets use channel 0 only).
// Covariance: Sigma = R S S^T R^T with S = diag(exp(log_scale)) (paper eq. 6); opacity =
// sigmoid(logit). The PLY export converts colour to the SH DC coefficient (ply.h).
// View-dependent colour (GaussianSet::sh_degree > 0, spherical_harmonics.h): the colour entries
// are the band-0 term and `sh_rest` holds the higher bands, channels x ShRestPerChannel(degree)
// values channel-major, or is empty (all zero: what seeding makes). Kept out of the fixed
// vector so a degree-0 map pays nothing; its gradient and Adam state are flat arrays of the same
// stride (RenderGradients::sh_rest, GaussianAdam).
#pragma once
#include <array>
#include <cmath>
#include <vector>

#include "core/types.h"
#include "map/spherical_harmonics.h"

namespace dkvins::map {

inline constexpr int kMean = 0, kLogScale = 3, kRotation = 6, kOpacity = 10, kColour = 11, kNumParams = 14;

struct Gaussian {
  std::array<double, kNumParams> p{};
  int seed_keyframe = -1;  // index of the keyframe that seeded it (loop deformation), -1: none
  std::vector<double> sh_rest;  // SH bands >= 1 (see above); empty: zero

  Vec3 mean() const { return {p[kMean], p[kMean + 1], p[kMean + 2]}; }
  Vec3 scale() const { return {std::exp(p[kLogScale]), std::exp(p[kLogScale + 1]), std::exp(p[kLogScale + 2])}; }
  Quat rotation() const {  // normalized
    return Quat(p[kRotation], p[kRotation + 1], p[kRotation + 2], p[kRotation + 3]).normalized();
  }
  double opacity() const { return 1.0 / (1.0 + std::exp(-p[kOpacity])); }
  double colour(int c) const { return p[kColour + c]; }
  void set_mean(const Vec3& m) { for (int i = 0; i < 3; ++i) p[kMean + i] = m[i]; }
  void set_rotation(const Quat& q) {
    p[kRotation] = q.w(); p[kRotation + 1] = q.x(); p[kRotation + 2] = q.y(); p[kRotation + 3] = q.z();
  }
};

// Gradient of a scalar loss with respect to one Gaussian's parameters (same layout).
using GaussianGrad = std::array<double, kNumParams>;

struct GaussianSet {
  int channels = 1;  // 1 (grey) or 3 (RGB)
  int sh_degree = 0;  // 0..3 (kMaxShDegree)
  std::vector<Gaussian> gaussians;
  size_t size() const { return gaussians.size(); }
  // Values per Gaussian in sh_rest (when not empty) and in the flat SH gradient / Adam arrays.
  int RestStride() const { return channels * ShRestPerChannel(sh_degree); }
};

// A Gaussian at `mean` with isotropic size `scale`, identity rotation, the given opacity and
// colour (all channels).
Gaussian MakeGaussian(const Vec3& mean, double scale, double opacity, double colour);

inline double Logit(double p) { return std::log(p / (1.0 - p)); }

// World covariance R S S^T R^T and the factor M = R S (Sigma = M M^T).
Mat3 CovarianceFactor(const Gaussian& g);

// d R / d q_k (k = w, x, y, z) for the rotation matrix of the *unit* quaternion q.
std::array<Mat3, 4> RotationMatrixDerivatives(const Quat& q);

}  // namespace dkvins::map
