// Exact minimum-distance queries among accepted points (a uniform grid of min_distance cells):
// the one spacing rule of the KLT tracker's and the matching tracker's feature selection.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <opencv2/core/types.hpp>

namespace dkvins::frontend {

// Free(p): no accepted point closer than min_distance (strictly); min_distance <= 0: always free.
class SpacingGrid {
 public:
  explicit SpacingGrid(double min_distance) : d_(min_distance), cell_(std::max(min_distance, 1.0)) {}
  bool Free(const cv::Point2f& p) const {
    if (d_ <= 0.0) return true;
    const int cx = Cell(p.x), cy = Cell(p.y);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        auto it = cells_.find(Key(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (const cv::Point2f& q : it->second) {
          const double ex = p.x - q.x, ey = p.y - q.y;
          if (ex * ex + ey * ey < d_ * d_) return false;
        }
      }
    return true;
  }
  void Add(const cv::Point2f& p) {
    if (d_ > 0.0) cells_[Key(Cell(p.x), Cell(p.y))].push_back(p);
  }

 private:
  int Cell(float v) const { return static_cast<int>(std::floor(v / cell_)); }
  static std::uint64_t Key(int x, int y) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x)) << 32) | static_cast<std::uint32_t>(y);
  }
  double d_, cell_;
  std::unordered_map<std::uint64_t, std::vector<cv::Point2f>> cells_;
};

}  // namespace dkvins::frontend
