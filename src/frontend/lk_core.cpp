#include "frontend/lk_core.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "core/cpu_features.h"
#include "frontend/lk_core_kernels.h"

namespace dkvins::frontend {
namespace {

// A window sum of products of the fixed-point values (x32 intensities, Scharr derivatives) times
// this is OpenCV's gradient matrix and mismatch vector: the eigenvalue threshold's units.
constexpr float kSumScale = 1.f / (1 << 20);

struct Kernels {
  lk::ExtractFn extract = lk::ExtractPortable;
  lk::MismatchFn mismatch = lk::MismatchPortable;
  bool avx2 = false;  // the kernels read whole chunks: see ChunksInside
};

Kernels Pick(LkKernels which) {
  Kernels k;
#if DKVINS_LK_AVX2
  if (which != LkKernels::kPortable && LkAvx2Available()) {
    k.extract = lk::ExtractAvx2;
    k.mismatch = lk::MismatchAvx2;
    k.avx2 = true;
  }
#endif
  return k;
}

// One pyramid level: the image and, for the pyramid tracked from, its derivatives.
struct Level {
  cv::Mat img, deriv;
};

bool HasBorder(const cv::Mat& m, int border) {
  cv::Size whole;
  cv::Point ofs;
  m.locateROI(whole, ofs);
  return ofs.x >= border && ofs.y >= border && whole.width - ofs.x - m.cols >= border &&
         whole.height - ofs.y - m.rows >= border;
}

// m itself when the allocation around it has `border` pixels on each side, else a bordered copy.
cv::Mat WithBorder(const cv::Mat& m, int border, int border_type) {
  if (HasBorder(m, border)) return m;
  cv::Mat big;
  cv::copyMakeBorder(m, big, border, border, border, border, border_type | cv::BORDER_ISOLATED);
  return big(cv::Rect(border, border, m.cols, m.rows));
}

// The derivatives as buildOpticalFlowPyramid stores them: Scharr dx, dy interleaved, zero border.
cv::Mat ScharrDerivatives(const cv::Mat& img, int border) {
  cv::Mat dx, dy, d;
  cv::Scharr(img, dx, CV_16S, 1, 0);
  cv::Scharr(img, dy, CV_16S, 0, 1);
  cv::merge(std::vector<cv::Mat>{dx, dy}, d);
  return WithBorder(d, border, cv::BORDER_CONSTANT);
}

// The levels of a pyramid in cv::buildOpticalFlowPyramid's layout (images, or image and
// derivatives alternating).
std::vector<Level> ReadPyramid(const std::vector<cv::Mat>& pyr, int border, bool derivatives, const char* name) {
  if (pyr.empty()) throw std::invalid_argument(fmt::format("TrackLkPyramid: the {} pyramid is empty", name));
  const bool stored = pyr.size() >= 2 && pyr[1].type() == CV_16SC2;
  const size_t step = stored ? 2 : 1;
  if (stored && pyr.size() % 2 != 0)
    throw std::invalid_argument(fmt::format("TrackLkPyramid: the {} pyramid lacks its last derivatives", name));
  std::vector<Level> levels;
  for (size_t i = 0; i < pyr.size(); i += step) {
    const cv::Mat& img = pyr[i];
    if (img.type() != CV_8UC1 || img.empty())
      throw std::invalid_argument(
          fmt::format("TrackLkPyramid: {} pyramid level {} must be a non-empty CV_8UC1 image", name, i / step));
    Level l;
    l.img = WithBorder(img, border, cv::BORDER_REFLECT_101);
    if (derivatives) {
      if (stored && pyr[i + 1].size() != img.size())
        throw std::invalid_argument(
            fmt::format("TrackLkPyramid: {} pyramid level {}: derivatives of another size", name, i / step));
      l.deriv = stored ? WithBorder(pyr[i + 1], border, cv::BORDER_CONSTANT) : ScharrDerivatives(img, border);
    }
    levels.push_back(l);
  }
  return levels;
}

struct Criteria {
  int max_iterations = 30;
  double epsilon2 = 1e-4;  // px^2
  float min_eig = 1e-4f;
};

// The window buffers of one thread.
class Scratch {
 public:
  explicit Scratch(int win) {
    t_.win = win;
    t_.stride = lk::kLanes * ((win + lk::kLanes - 1) / lk::kLanes);
    buf_.assign(3 * static_cast<size_t>(win) * t_.stride, 0);
    t_.I = buf_.data();
    t_.Ix = t_.I + static_cast<size_t>(win) * t_.stride;
    t_.Iy = t_.Ix + static_cast<size_t>(win) * t_.stride;
  }
  lk::Window* window() { return &t_; }

 private:
  std::vector<int16_t> buf_;
  lk::Window t_;
};

lk::Weights MakeWeights(float a, float b) {
  constexpr float kOne = 1 << lk::kWeightBits;
  lk::Weights w;
  w.w00 = static_cast<int>(std::lrint((1.f - a) * (1.f - b) * kOne));
  w.w01 = static_cast<int>(std::lrint(a * (1.f - b) * kOne));
  w.w10 = static_cast<int>(std::lrint((1.f - a) * b * kOne));
  w.w11 = (1 << lk::kWeightBits) - w.w00 - w.w01 - w.w10;
  return w;
}

// floor(v) when a window whose top-left is v lies (with the border) in [-win, size): the
// bounds test, NaN and huge values included.
bool FloorInside(float v, int win, int size, int* out) {
  if (!(v >= static_cast<float>(-win) && v < static_cast<float>(size))) return false;
  *out = static_cast<int>(std::floor(v));
  return *out >= -win && *out < size;
}

// Whether whole chunks of the window at top_left (rows 0..win, pixels up to kLanes x chunks)
// stay in m's allocation: always but at its very end (the bottom-right corner of the border).
bool ChunksInside(const cv::Mat& m, const uint8_t* top_left, int win, int stride) {
  return top_left + win * m.step[0] + (stride + 1) * m.elemSize() <= m.datalimit;
}

// One level of one point: `prev` the window's top-left in the from image, *cur the estimate of
// the point (updated). False when the window leaves the image or the gradient is too weak.
bool TrackLevel(const Level& from, const Level& to, cv::Point2f prev, cv::Point2f* cur, const Criteria& c,
                const Kernels& k, lk::Window* t) {
  const int win = t->win;
  const cv::Point2f half((win - 1) * 0.5f, (win - 1) * 0.5f);
  int px, py;
  if (!FloorInside(prev.x, win, from.deriv.cols, &px) || !FloorInside(prev.y, win, from.deriv.rows, &py))
    return false;
  lk::Weights w = MakeWeights(prev.x - px, prev.y - py);
  const uint8_t* ip = from.img.data + py * static_cast<ptrdiff_t>(from.img.step[0]) + px;
  const uint8_t* dp = from.deriv.data + py * static_cast<ptrdiff_t>(from.deriv.step[0]) + 4 * px;
  const bool wide = k.avx2 && ChunksInside(from.img, ip, win, t->stride) && ChunksInside(from.deriv, dp, win, t->stride);
  const lk::GradientSums g = (wide ? k.extract : lk::ExtractPortable)(
      ip, from.img.step[0], reinterpret_cast<const int16_t*>(dp), from.deriv.step[0] / 2, w, t);
  const float a11 = static_cast<float>(g.xx) * kSumScale, a12 = static_cast<float>(g.xy) * kSumScale,
              a22 = static_cast<float>(g.yy) * kSumScale;
  const float det = a11 * a22 - a12 * a12;
  const float min_eig = (a22 + a11 - std::sqrt((a11 - a22) * (a11 - a22) + 4.f * a12 * a12)) / (2 * win * win);
  if (min_eig < c.min_eig || det < FLT_EPSILON) return false;
  const float inv_det = 1.f / det;

  cv::Point2f next = *cur - half, prev_delta;
  for (int j = 0; j < c.max_iterations; ++j) {
    int nx, ny;
    if (!FloorInside(next.x, win, to.img.cols, &nx) || !FloorInside(next.y, win, to.img.rows, &ny)) return false;
    w = MakeWeights(next.x - nx, next.y - ny);
    const uint8_t* jp = to.img.data + ny * static_cast<ptrdiff_t>(to.img.step[0]) + nx;
    const lk::MismatchSums m = (k.avx2 && ChunksInside(to.img, jp, win, t->stride) ? k.mismatch : lk::MismatchPortable)(
        jp, to.img.step[0], w, *t);
    const float b1 = static_cast<float>(m.x) * kSumScale, b2 = static_cast<float>(m.y) * kSumScale;
    // The Gauss-Newton step of the window's brightness constancy: -G^-1 b.
    const cv::Point2f delta((a12 * b2 - a22 * b1) * inv_det, (a12 * b1 - a11 * b2) * inv_det);
    next += delta;
    *cur = next + half;
    if (delta.ddot(delta) <= c.epsilon2) break;
    // Oscillating between two positions: take the middle (Bouguet's implementation, OpenCV).
    if (j > 0 && std::abs(delta.x + prev_delta.x) < 0.01 && std::abs(delta.y + prev_delta.y) < 0.01) {
      *cur -= delta * 0.5f;
      break;
    }
    prev_delta = delta;
  }
  return true;
}

// One point, coarse to fine: each level starts at twice the finer estimate of the coarser one.
uint8_t TrackPoint(const std::vector<Level>& from, const std::vector<Level>& to, int max_level, cv::Point2f p,
                   cv::Point2f* q, const Criteria& c, const Kernels& k, lk::Window* t) {
  const cv::Point2f half((t->win - 1) * 0.5f, (t->win - 1) * 0.5f);
  cv::Point2f cur;
  uint8_t status = 1;
  for (int level = max_level; level >= 0; --level) {
    const float scale = static_cast<float>(1. / (1 << level));
    cur = level == max_level ? *q * scale : cur * 2.f;
    // A coarse level that fails leaves its start to the next one; only level 0 decides.
    if (!TrackLevel(from[level], to[level], p * scale - half, &cur, c, k, t) && level == 0) status = 0;
  }
  *q = cur;
  return status;
}

}  // namespace

bool LkAvx2Available() {
#if DKVINS_LK_AVX2
  return CpuHasAvx2();
#else
  return false;
#endif
}

std::vector<uint8_t> TrackLkPyramid(const std::vector<cv::Mat>& from_pyr, const std::vector<cv::Mat>& to_pyr,
                                    const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>* to,
                                    const LkParams& params, LkKernels kernels) {
  const int win = params.window;
  if (win < 3 || win % 2 == 0) throw std::invalid_argument(fmt::format("TrackLkPyramid: window must be odd and >= 3, got {}", win));
  if (to == nullptr || to->size() != from.size())
    throw std::invalid_argument("TrackLkPyramid: *to must hold one initial guess per point");
  std::vector<uint8_t> status(from.size(), 1);
  if (from.empty()) return status;
  const std::vector<Level> a = ReadPyramid(from_pyr, win, true, "from");
  const std::vector<Level> b = ReadPyramid(to_pyr, win, false, "to");
  const int max_level = std::min({std::max(params.max_level, 0), static_cast<int>(a.size()) - 1,
                                  static_cast<int>(b.size()) - 1});
  for (int l = 0; l <= max_level; ++l)
    if (a[l].img.size() != b[l].img.size())
      throw std::invalid_argument(fmt::format("TrackLkPyramid: level {} sizes differ ({}x{} vs {}x{})", l, a[l].img.cols,
                                              a[l].img.rows, b[l].img.cols, b[l].img.rows));
  Criteria c;  // clamped as cv::calcOpticalFlowPyrLK clamps them
  c.max_iterations = std::clamp(params.max_iterations, 0, 100);
  const double eps = std::clamp(params.epsilon, 0.0, 10.0);
  c.epsilon2 = eps * eps;
  c.min_eig = params.min_eig_threshold;
  const Kernels k = Pick(kernels);
  // Points are independent: any split over threads gives the same results.
  cv::parallel_for_(cv::Range(0, static_cast<int>(from.size())), [&](const cv::Range& r) {
    Scratch s(win);
    for (int i = r.start; i < r.end; ++i) status[i] = TrackPoint(a, b, max_level, from[i], &(*to)[i], c, k, s.window());
  });
  return status;
}

}  // namespace dkvins::frontend
