// Synthetic image degradations for front-end benchmarks: linear motion blur, low light (gamma,
// gain, shot and read noise) and Gaussian sensor noise, applied to 8-bit grey images.
//
// Order (what a camera does): blur the scene radiance, then the sensor response
//   s   = 255 * gain * (I_blur / 255)^gamma                      (grey levels)
//   out = clamp(round(s + sqrt(shot * s + read^2) * z1 + noise * z2)),  z1, z2 ~ N(0, 1)
// i.e. shot noise as the Gaussian approximation of Poisson photon noise (variance proportional
// to the signal, Healey & Kondepudy 1994), read noise and an extra additive sensor noise.
// Noise is drawn from a counter-based hash of (seed, frame, camera, pixel): the same spec, frame
// and camera give the same bytes on every run and with any threading.
//
// Spec strings: comma-separated key=value, e.g. "blur=9,angle=30,gamma=2.2,gain=0.3,noise=4".
// Keys: blur (px, >= 0, sub-pixel), angle (deg, counter-clockwise from +x as seen on screen),
// gamma (> 0), gain (> 0), shot (>= 0, variance per grey level of signal), read (>= 0, grey
// levels), noise (>= 0, grey levels), seed (unsigned integer). "clean" or "" = no degradation.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace dkvins::sim {

struct DegradationSpec {
  std::string label = "clean";  // the spec text as given ("clean" for none)
  double blur_length_px = 0.0;  // length of the straight streak; <= 0: no blur
  double blur_angle_deg = 0.0;
  double gamma = 1.0;
  double gain = 1.0;
  double shot = 0.0;
  double read = 0.0;
  double noise = 0.0;
  std::uint64_t seed = 1;

  bool IsClean() const;
  std::string Check() const;  // "" when valid, else names the bad field
};

// Parses one spec ("clean", "", or key=value list). Throws ConfigError naming the bad token.
DegradationSpec ParseDegradationSpec(const std::string& text);
// Several specs separated by ';' (empty items are skipped).
std::vector<DegradationSpec> ParseDegradationList(const std::string& text);

// Normalized (sums to 1) CV_32F line kernel of the given length and angle, odd square size,
// centred: the streak runs from -L/2 to +L/2 along (cos a, -sin a) in image coordinates (y
// down). The continuous segment is sampled densely and splatted bilinearly, so fractional
// lengths are honoured. length <= 0 gives the 1x1 identity kernel.
cv::Mat MotionBlurKernel(double length_px, double angle_deg);

// Per-frame, per-camera noise seed derived from the spec seed (SplitMix64 mixing).
std::uint64_t FrameSeed(std::uint64_t base_seed, std::uint64_t frame_index, int camera_index);

// Degraded copy of an 8-bit grey image (CV_8UC1; 3-channel images are converted to grey).
// Empty input gives an empty output. Throws ConfigError when spec.Check() fails and DataError on
// an unsupported image type.
cv::Mat DegradeImage(const cv::Mat& image, const DegradationSpec& spec, std::uint64_t frame_index,
                     int camera_index);

}  // namespace dkvins::sim
