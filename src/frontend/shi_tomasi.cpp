#include "frontend/shi_tomasi.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace dkvins {
namespace {

struct Candidate {
  float value;
  int index;  // y * width + x
};

}  // namespace

std::vector<cv::Point2f> DetectShiTomasiInMask(const cv::Mat& img, const cv::Mat& mask, int max_corners,
                                               double quality_level, double min_distance, int cell_px) {
  CV_Assert(img.type() == CV_8UC1 && mask.type() == CV_8UC1 && mask.size() == img.size() && cell_px > 0);
  const int w = img.cols, h = img.rows;
  std::vector<cv::Point2f> corners;
  if (w < 3 || h < 3 || max_corners <= 0) return corners;

  // Cells with at least one allowed pixel, as horizontal runs per cell row.
  const int gw = (w + cell_px - 1) / cell_px, gh = (h + cell_px - 1) / cell_px;
  std::vector<cv::Rect> runs;
  for (int gy = 0; gy < gh; ++gy) {
    int start = -1;
    for (int gx = 0; gx <= gw; ++gx) {
      bool active = false;
      if (gx < gw) {
        const cv::Rect cell(gx * cell_px, gy * cell_px, std::min(cell_px, w - gx * cell_px),
                            std::min(cell_px, h - gy * cell_px));
        active = cv::countNonZero(mask(cell)) > 0;
      }
      if (active && start < 0) start = gx;
      if (!active && start >= 0) {
        const int x0 = start * cell_px, y0 = gy * cell_px;
        runs.emplace_back(x0, y0, std::min(gx * cell_px, w) - x0, std::min(cell_px, h - y0));
        start = -1;
      }
    }
  }
  if (runs.empty()) return corners;

  // Eigenvalues on each run grown by 1 px (the 3x3 maximum test looks there), computed on the
  // run grown by 2 px: Sobel reads the image around a view as it would for the whole image,
  // and the box filter's border effect stays in the outer pixel ring, which is thrown away.
  const cv::Rect image_rect(0, 0, w, h);
  cv::Mat eig(h, w, CV_32FC1, cv::Scalar(0));
  cv::Mat part;
  for (const cv::Rect& r : runs) {
    const cv::Rect keep = cv::Rect(r.x - 1, r.y - 1, r.width + 2, r.height + 2) & image_rect;
    const cv::Rect calc = cv::Rect(r.x - 2, r.y - 2, r.width + 4, r.height + 4) & image_rect;
    cv::cornerMinEigenVal(img(calc), part, 3, 3);
    part(keep - calc.tl()).copyTo(eig(keep));
  }

  double max_val = 0.0;
  for (const cv::Rect& r : runs)
    for (int y = r.y; y < r.y + r.height; ++y) {
      const float* e = eig.ptr<float>(y);
      const uchar* m = mask.ptr<uchar>(y);
      for (int x = r.x; x < r.x + r.width; ++x)
        if (m[x] && e[x] > max_val) max_val = e[x];
    }
  const float thr = static_cast<float>(max_val * quality_level);

  // Local maxima above the threshold (goodFeaturesToTrack: thresholded map equal to its 3x3
  // dilation), image border excluded.
  std::vector<Candidate> cand;
  for (const cv::Rect& r : runs)
    for (int y = std::max(r.y, 1); y < std::min(r.y + r.height, h - 1); ++y) {
      const float* e0 = eig.ptr<float>(y - 1);
      const float* e1 = eig.ptr<float>(y);
      const float* e2 = eig.ptr<float>(y + 1);
      const uchar* m = mask.ptr<uchar>(y);
      for (int x = std::max(r.x, 1); x < std::min(r.x + r.width, w - 1); ++x) {
        const float v = e1[x];
        if (!m[x] || !(v > thr)) continue;
        if (v < e0[x - 1] || v < e0[x] || v < e0[x + 1] || v < e1[x - 1] || v < e1[x + 1] || v < e2[x - 1] ||
            v < e2[x] || v < e2[x + 1])
          continue;
        cand.push_back({v, y * w + x});
      }
    }
  // Strongest first; equal values: later pixel first (as OpenCV's pointer order).
  std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    return a.value != b.value ? a.value > b.value : a.index > b.index;
  });

  // Greedy minimum distance on a grid of min_distance cells.
  const bool spaced = min_distance >= 1.0;
  const int cs = spaced ? static_cast<int>(std::lround(min_distance)) : 1;
  const int cgw = (w + cs - 1) / cs, cgh = (h + cs - 1) / cs;
  std::vector<std::vector<cv::Point2f>> grid(spaced ? static_cast<size_t>(cgw) * cgh : 0);
  const double d2 = min_distance * min_distance;
  for (const Candidate& c : cand) {
    const int x = c.index % w, y = c.index / w;
    if (spaced) {
      const int cx = x / cs, cy = y / cs;
      bool good = true;
      for (int yy = std::max(cy - 1, 0); good && yy <= std::min(cy + 1, cgh - 1); ++yy)
        for (int xx = std::max(cx - 1, 0); good && xx <= std::min(cx + 1, cgw - 1); ++xx)
          for (const cv::Point2f& q : grid[static_cast<size_t>(yy) * cgw + xx]) {
            const double dx = x - q.x, dy = y - q.y;
            if (dx * dx + dy * dy < d2) {
              good = false;
              break;
            }
          }
      if (!good) continue;
      grid[static_cast<size_t>(cy) * cgw + cx].emplace_back(static_cast<float>(x), static_cast<float>(y));
    }
    corners.emplace_back(static_cast<float>(x), static_cast<float>(y));
    if (static_cast<int>(corners.size()) >= max_corners) break;
  }
  return corners;
}

}  // namespace dkvins
