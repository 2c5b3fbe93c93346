#include "sim/texture.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace dkvins::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

Texture Texture::Constant(int width, int height, float value) {
  Texture t;
  t.levels_.push_back({width, height, std::vector<float>(static_cast<size_t>(width) * height, value)});
  t.BuildPyramid();
  return t;
}

Texture Texture::Procedural(int width, int height, double texel_size_m, std::uint32_t seed, double density,
                            double contrast) {
  Texture t;
  Level l0{width, height, std::vector<float>(static_cast<size_t>(width) * height)};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  // Smooth background: a few low-frequency cosines around mid grey.
  const double fx1 = (0.5 + U(rng)) * 2.0 * kPi / width, fy1 = (0.5 + U(rng)) * 2.0 * kPi / height;
  const double fx2 = (1.5 + 2 * U(rng)) * 2.0 * kPi / width, fy2 = (1.5 + 2 * U(rng)) * 2.0 * kPi / height;
  const double p1 = U(rng) * 6.28, p2 = U(rng) * 6.28;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      l0.v[static_cast<size_t>(y) * width + x] =
          static_cast<float>(128.0 + contrast * 30.0 * std::cos(fx1 * x + fy1 * y + p1) +
                             contrast * 20.0 * std::cos(fx2 * x - fy2 * y + p2));

  auto fill_rect = [&](int x0, int y0, int x1, int y1, float v) {
    x0 = std::max(x0, 0), y0 = std::max(y0, 0), x1 = std::min(x1, width), y1 = std::min(y1, height);
    if (x0 >= x1 || y0 >= y1) return;
    for (int y = y0; y < y1; ++y) std::fill(&l0.v[static_cast<size_t>(y) * width + x0], &l0.v[static_cast<size_t>(y) * width] + x1, v);
  };
  const double area = static_cast<double>(width) * height;
  // (scale in m, fraction of the area covered): coarse blobs first, sparse fine detail last,
  // so that corners exist at every scale without turning into noise.
  const double scales[][2] = {{0.8, 0.8}, {0.4, 0.5}, {0.2, 0.35}, {0.1, 0.22}, {0.05, 0.12}, {0.025, 0.06}};
  for (const auto& sc : scales) {
    const double s = sc[0] / texel_size_m;  // in texels
    if (s < 3.0) continue;
    const int count = static_cast<int>(density * sc[1] * area / (s * s)) + (density > 0.0 ? 1 : 0);
    for (int i = 0; i < count; ++i) {
      const double cx = U(rng) * width, cy = U(rng) * height;
      const double w = s * (0.4 + 1.2 * U(rng)), h = s * (0.4 + 1.2 * U(rng));
      const float v = static_cast<float>(255.0 * U(rng));
      const double kind = U(rng);
      if (kind < 0.6) {
        fill_rect(static_cast<int>(cx - w / 2), static_cast<int>(cy - h / 2), static_cast<int>(cx + w / 2),
                  static_cast<int>(cy + h / 2), v);
      } else if (kind < 0.85) {  // disc
        const double r = 0.5 * w, r2 = r * r;
        for (int y = std::max(0, static_cast<int>(cy - r)); y < std::min(height, static_cast<int>(cy + r) + 1); ++y)
          for (int x = std::max(0, static_cast<int>(cx - r)); x < std::min(width, static_cast<int>(cx + r) + 1); ++x) {
            const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
            if (dx * dx + dy * dy <= r2) l0.v[static_cast<size_t>(y) * width + x] = v;
          }
      } else {  // 3x3 checker patch of two values
        const float v2 = static_cast<float>(255.0 * U(rng));
        const double c = w / 3.0;
        for (int j = 0; j < 3; ++j)
          for (int k = 0; k < 3; ++k)
            fill_rect(static_cast<int>(cx + (k - 1.5) * c), static_cast<int>(cy + (j - 1.5) * c),
                      static_cast<int>(cx + (k - 0.5) * c), static_cast<int>(cy + (j - 0.5) * c), ((j + k) % 2) ? v : v2);
      }
    }
  }
  t.levels_.push_back(std::move(l0));
  t.BuildPyramid();
  return t;
}

void Texture::BuildPyramid() {
  while (levels_.back().w > 1 && levels_.back().h > 1 && levels_.size() < 12) {
    const Level& a = levels_.back();
    Level b{std::max(1, a.w / 2), std::max(1, a.h / 2), {}};
    b.v.resize(static_cast<size_t>(b.w) * b.h);
    for (int y = 0; y < b.h; ++y)
      for (int x = 0; x < b.w; ++x) {
        const int x0 = 2 * x, y0 = 2 * y;
        const int x1 = std::min(x0 + 1, a.w - 1), y1 = std::min(y0 + 1, a.h - 1);
        b.v[static_cast<size_t>(y) * b.w + x] =
            0.25f * (a.v[static_cast<size_t>(y0) * a.w + x0] + a.v[static_cast<size_t>(y0) * a.w + x1] +
                     a.v[static_cast<size_t>(y1) * a.w + x0] + a.v[static_cast<size_t>(y1) * a.w + x1]);
      }
    levels_.push_back(std::move(b));
  }
}

float Texture::At(int x, int y) const {
  const Level& l = levels_[0];
  x = std::clamp(x, 0, l.w - 1);
  y = std::clamp(y, 0, l.h - 1);
  return l.v[static_cast<size_t>(y) * l.w + x];
}

float Texture::BilinearLevel(int level, double x, double y) const {
  const Level& l = levels_[level];
  const double scale = 1.0 / static_cast<double>(1 << level);
  const double fx = x * scale - 0.5, fy = y * scale - 0.5;
  const double flx = std::floor(fx), fly = std::floor(fy);
  const double ax = fx - flx, ay = fy - fly;
  const int ix = static_cast<int>(flx), iy = static_cast<int>(fly);
  const int x0 = std::clamp(ix, 0, l.w - 1), x1 = std::clamp(ix + 1, 0, l.w - 1);
  const int y0 = std::clamp(iy, 0, l.h - 1), y1 = std::clamp(iy + 1, 0, l.h - 1);
  const float* r0 = &l.v[static_cast<size_t>(y0) * l.w];
  const float* r1 = &l.v[static_cast<size_t>(y1) * l.w];
  const double top = r0[x0] + ax * (r0[x1] - r0[x0]);
  const double bot = r1[x0] + ax * (r1[x1] - r1[x0]);
  return static_cast<float>(top + ay * (bot - top));
}

float Texture::Filtered(double x, double y, double footprint_texels) const {
  if (footprint_texels <= 1.0) return BilinearLevel(0, x, y);
  // log2 with a linear mantissa (exact at powers of two, within 0.09 between): cheaper than
  // std::log2 and only decides the blend between two mip levels.
  int e = 0;
  const double m = std::frexp(footprint_texels, &e);  // footprint = m 2^e, m in [0.5, 1)
  const double lod = std::min(e - 2.0 + 2.0 * m, static_cast<double>(num_levels() - 1));
  const int l0 = static_cast<int>(lod);
  if (l0 >= num_levels() - 1) return BilinearLevel(num_levels() - 1, x, y);
  const double a = lod - l0;
  const float v0 = BilinearLevel(l0, x, y), v1 = BilinearLevel(l0 + 1, x, y);
  return static_cast<float>(v0 + a * (v1 - v0));
}

}  // namespace dkvins::sim
