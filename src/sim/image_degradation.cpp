#include "sim/image_degradation.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace dkvins::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::uint64_t Mix(std::uint64_t x) {  // SplitMix64 finalizer (Steele, Lea & Flood 2014)
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Uniform in (0, 1) from 53 hash bits, never 0 (log in Box-Muller).
double Uniform(std::uint64_t h) { return (static_cast<double>(h >> 11) + 0.5) * (1.0 / 9007199254740992.0); }

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

double ParseNumber(const std::string& token, const std::string& value, const std::string& spec) {
  const char* begin = value.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (value.empty() || end != begin + value.size() || errno == ERANGE || !std::isfinite(v))
    throw ConfigError(fmt::format("degradation '{}': token '{}': '{}' is not a finite number", spec, token, value));
  return v;
}

}  // namespace

bool DegradationSpec::IsClean() const {
  return blur_length_px <= 0.0 && gamma == 1.0 && gain == 1.0 && shot == 0.0 && read == 0.0 && noise == 0.0;
}

std::string DegradationSpec::Check() const {
  if (!std::isfinite(blur_length_px) || blur_length_px < 0.0 || blur_length_px > 200.0)
    return fmt::format("blur={}: length must be in [0, 200] px", blur_length_px);
  if (!std::isfinite(blur_angle_deg)) return "angle: must be finite";
  if (!std::isfinite(gamma) || gamma <= 0.0 || gamma > 10.0) return fmt::format("gamma={}: must be in (0, 10]", gamma);
  if (!std::isfinite(gain) || gain <= 0.0 || gain > 100.0) return fmt::format("gain={}: must be in (0, 100]", gain);
  if (!std::isfinite(shot) || shot < 0.0) return fmt::format("shot={}: must be >= 0", shot);
  if (!std::isfinite(read) || read < 0.0) return fmt::format("read={}: must be >= 0", read);
  if (!std::isfinite(noise) || noise < 0.0) return fmt::format("noise={}: must be >= 0", noise);
  return "";
}

DegradationSpec ParseDegradationSpec(const std::string& text) {
  DegradationSpec s;
  const std::string spec = Trim(text);
  if (spec.empty() || spec == "clean") return s;
  s.label = spec;
  size_t pos = 0;
  while (pos <= spec.size()) {
    const size_t comma = std::min(spec.find(',', pos), spec.size());
    const std::string token = Trim(spec.substr(pos, comma - pos));
    pos = comma + 1;
    if (token.empty()) throw ConfigError(fmt::format("degradation '{}': empty token (stray ',')", spec));
    const size_t eq = token.find('=');
    if (eq == std::string::npos)
      throw ConfigError(fmt::format("degradation '{}': token '{}' is not key=value", spec, token));
    const std::string key = Trim(token.substr(0, eq)), value = Trim(token.substr(eq + 1));
    if (key == "seed") {
      const double v = ParseNumber(token, value, spec);
      if (v < 0 || v != std::floor(v) || v > 9.0e15)
        throw ConfigError(fmt::format("degradation '{}': token '{}': seed must be a non-negative integer", spec, token));
      s.seed = static_cast<std::uint64_t>(v);
      continue;
    }
    double* field = key == "blur"    ? &s.blur_length_px
                    : key == "angle" ? &s.blur_angle_deg
                    : key == "gamma" ? &s.gamma
                    : key == "gain"  ? &s.gain
                    : key == "shot"  ? &s.shot
                    : key == "read"  ? &s.read
                    : key == "noise" ? &s.noise
                                     : nullptr;
    if (!field)
      throw ConfigError(fmt::format(
          "degradation '{}': token '{}': unknown key '{}' (known: blur, angle, gamma, gain, shot, read, noise, seed)",
          spec, token, key));
    *field = ParseNumber(token, value, spec);
    // Check each field as it comes so the error names the token.
    if (const std::string e = s.Check(); !e.empty())
      throw ConfigError(fmt::format("degradation '{}': token '{}': {}", spec, token, e));
  }
  return s;
}

std::vector<DegradationSpec> ParseDegradationList(const std::string& text) {
  std::vector<DegradationSpec> out;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t semi = std::min(text.find(';', pos), text.size());
    const std::string item = Trim(text.substr(pos, semi - pos));
    pos = semi + 1;
    if (!item.empty()) out.push_back(ParseDegradationSpec(item));
  }
  return out;
}

cv::Mat MotionBlurKernel(double length_px, double angle_deg) {
  if (!(length_px > 0.0)) return cv::Mat::ones(1, 1, CV_32F);
  const int half = static_cast<int>(std::ceil(0.5 * length_px)) + 1;
  const int size = 2 * half + 1;
  cv::Mat k = cv::Mat::zeros(size, size, CV_32F);
  const double a = angle_deg * kPi / 180.0;
  const double dx = std::cos(a), dy = -std::sin(a);  // image y points down
  // Midpoint samples of the segment, 32 per pixel of length, each splatted bilinearly.
  const int n = std::max(2, static_cast<int>(std::ceil(32.0 * length_px)));
  for (int i = 0; i < n; ++i) {
    const double s = ((i + 0.5) / n - 0.5) * length_px;
    const double x = half + s * dx, y = half + s * dy;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    k.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
    k.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
    k.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
    k.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
  }
  k /= cv::sum(k)[0];
  return k;
}

std::uint64_t FrameSeed(std::uint64_t base_seed, std::uint64_t frame_index, int camera_index) {
  return Mix(Mix(base_seed) ^ Mix(frame_index * 2 + static_cast<std::uint64_t>(camera_index & 1) + 0x51ED));
}

cv::Mat DegradeImage(const cv::Mat& image, const DegradationSpec& spec, std::uint64_t frame_index, int camera_index) {
  if (const std::string e = spec.Check(); !e.empty())
    throw ConfigError(fmt::format("degradation '{}': {}", spec.label, e));
  if (image.empty()) return cv::Mat();
  cv::Mat grey;
  if (image.type() == CV_8UC1)
    grey = image;
  else if (image.type() == CV_8UC3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    throw DataError(fmt::format("degradation '{}': image type {} is not 8-bit grey or BGR", spec.label, image.type()));
  if (spec.IsClean()) return grey.clone();

  cv::Mat f;
  grey.convertTo(f, CV_32F);
  if (spec.blur_length_px > 0.0) {
    cv::Mat blurred;
    // The kernel is point-symmetric, so correlation (filter2D) equals convolution.
    cv::filter2D(f, blurred, CV_32F, MotionBlurKernel(spec.blur_length_px, spec.blur_angle_deg), cv::Point(-1, -1),
                 0.0, cv::BORDER_REFLECT);
    f = blurred;
  }
  const bool tone = spec.gamma != 1.0 || spec.gain != 1.0;
  const bool noisy = spec.shot > 0.0 || spec.read > 0.0 || spec.noise > 0.0;
  const std::uint64_t seed = FrameSeed(spec.seed, frame_index, camera_index);
  const double read2 = spec.read * spec.read, noise2 = spec.noise * spec.noise;
  cv::Mat out(f.size(), CV_8UC1);
  for (int r = 0; r < f.rows; ++r) {
    const float* in = f.ptr<float>(r);
    std::uint8_t* o = out.ptr<std::uint8_t>(r);
    for (int c = 0; c < f.cols; ++c) {
      double v = in[c];
      if (tone) v = 255.0 * spec.gain * std::pow(std::max(v, 0.0) / 255.0, spec.gamma);
      if (noisy) {
        // Shot + read + sensor noise are independent Gaussians: one draw with the summed variance.
        const std::uint64_t h = Mix(seed + static_cast<std::uint64_t>(r) * static_cast<std::uint64_t>(f.cols) +
                                    static_cast<std::uint64_t>(c));
        const double z = std::sqrt(-2.0 * std::log(Uniform(h))) * std::cos(2.0 * kPi * Uniform(Mix(h)));
        v += std::sqrt(spec.shot * std::max(v, 0.0) + read2 + noise2) * z;
      }
      o[c] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return out;
}

}  // namespace dkvins::sim
