// Planar floating-point image, values in [0, 1]: data[(c * height + y) * width + x].
#pragma once
#include <vector>

namespace dkvins::map {

struct Image {
  int width = 0, height = 0, channels = 1;
  std::vector<double> data;

  Image() = default;
  Image(int w, int h, int c, double fill = 0.0) : width(w), height(h), channels(c), data(size_t(w) * h * c, fill) {}
  size_t pixels() const { return size_t(width) * height; }
  double& at(int c, int y, int x) { return data[(size_t(c) * height + y) * width + x]; }
  double at(int c, int y, int x) const { return data[(size_t(c) * height + y) * width + x]; }
  bool SameShape(const Image& o) const { return width == o.width && height == o.height && channels == o.channels; }
};

}  // namespace dkvins::map
