// Procedural grey-level textures with a mip pyramid for area-filtered sampling.
#pragma once
#include <cstdint>
#include <vector>

namespace dkvins::sim {

class Texture {
 public:
  Texture() = default;
  // A width x height texture of random rectangles, discs and checker patches at several
  // scales (strong corners for KLT / descriptors), on a smooth background. Deterministic in seed.
  // density scales the number of shapes, contrast the background's cosines (1, 1: the default
  // room; small values: the low-texture room's walls, sim/scene.h).
  static Texture Procedural(int width, int height, double texel_size_m, std::uint32_t seed, double density = 1.0,
                            double contrast = 1.0);
  // Uniform value (for tests).
  static Texture Constant(int width, int height, float value);

  int width() const { return levels_.empty() ? 0 : levels_[0].w; }
  int height() const { return levels_.empty() ? 0 : levels_[0].h; }
  // Bilinear at level 0; (x, y) in texels, texel centres at integer + 0.5. Clamped at borders.
  float Bilinear(double x, double y) const { return BilinearLevel(0, x, y); }
  // Trilinear: footprint = size of one image pixel on the surface, in texels.
  float Filtered(double x, double y, double footprint_texels) const;
  int num_levels() const { return static_cast<int>(levels_.size()); }
  // Raw texel at level 0 (clamped).
  float At(int x, int y) const;

 private:
  struct Level {
    int w = 0, h = 0;
    std::vector<float> v;
  };
  float BilinearLevel(int level, double x, double y) const;
  void BuildPyramid();
  std::vector<Level> levels_;
};

}  // namespace dkvins::sim
