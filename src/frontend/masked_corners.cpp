#include "frontend/masked_corners.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

#include <emmintrin.h>
#include <opencv2/imgproc.hpp>

namespace dkvins::frontend {
namespace {

constexpr int kChunk = 8;  // pixels per chunk: a chunk's scores are computed when one of them is needed

// A byte per kChunk-pixel chunk of each row: whether any need pixel lies in it.
std::vector<std::uint8_t> ChunkFlags(const cv::Mat& need, int chunks) {
  std::vector<std::uint8_t> flags(static_cast<size_t>(need.rows) * chunks, 0);
  for (int y = 0; y < need.rows; ++y) {
    const std::uint8_t* m = need.ptr<std::uint8_t>(y);
    for (int k = 0; k < chunks; ++k) {
      const int x0 = k * kChunk, x1 = std::min(need.cols, x0 + kChunk);
      std::uint64_t v = 0;
      if (x1 - x0 == kChunk)
        std::memcpy(&v, m + x0, 8);
      else
        for (int x = x0; x < x1; ++x) v |= m[x];
      flags[static_cast<size_t>(y) * chunks + k] = v != 0;
    }
  }
  return flags;
}

// Two floats at p as two doubles.
inline __m128d Load2(const float* p) {
  return _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}

}  // namespace

cv::Mat MinEigenValWhere(const cv::Mat& img, const cv::Mat& need) {
  CV_Assert(img.type() == CV_8UC1 && need.type() == CV_8UC1 && need.size() == img.size());
  const int w = img.cols, h = img.rows;
  cv::Mat eig;
  if (w < 3 || h < 3) {  // reflection needs 2 pixels a side; not worth a path of its own
    cv::cornerMinEigenVal(img, eig, 3, 3);
    return eig;
  }
  // OpenCV 4's cornerMinEigenVal: Sobel 3x3 scaled by 1 / ((1 << (3 - 1)) * block 3 * 255); the
  // products dx^2, dx dy, dy^2 summed over 3x3 (BORDER_REFLECT_101) by boxFilter in double: each
  // row's three neighbours left to right, then a running sum down each column (the new row
  // added, the result rounded to float, the oldest row subtracted); the smaller eigenvalue in
  // float. The sums are not always exact (Sobel's fused multiply-adds leave residues of 1e-11
  // where a gradient cancels), so the same order matters: the running sums cover every row and
  // column; only the rounding and the eigenvalue are skipped where nothing needs them.
  const double scale = 1.0 / (4.0 * 3.0 * 255.0);
  cv::Mat dx, dy;
  cv::Sobel(img, dx, CV_32F, 1, 0, 3, scale, 0, cv::BORDER_DEFAULT);
  cv::Sobel(img, dy, CV_32F, 0, 1, 3, scale, 0, cv::BORDER_DEFAULT);
  eig.create(img.size(), CV_32FC1);

  const int chunks = (w + kChunk - 1) / kChunk, width = chunks * kChunk;
  const size_t plane = static_cast<size_t>(width);
  const std::vector<std::uint8_t> eflag = ChunkFlags(need, chunks);
  // Products of one row, padded by one reflected pixel a side (zeros up to the chunk grid).
  std::vector<float> prod(3 * (plane + 4), 0.0f);
  // Row sums of the products (double, 3 planes) of three rows (a ring), and the column sums.
  std::vector<double> ring(9 * plane, 0.0), sum(3 * plane, 0.0);
  auto row_sums = [&](int r) {  // row r's sums, r reflected into the image
    r = r < 0 ? -r : (r >= h ? 2 * h - 2 - r : r);
    return ring.data() + 3 * plane * (r % 3);
  };
  auto compute_row = [&](int r) {
    const float* ux = dx.ptr<float>(r);
    const float* uy = dy.ptr<float>(r);
    float* p[3] = {prod.data() + 1, prod.data() + plane + 5, prod.data() + 2 * (plane + 4) + 1};
    int x = 0;
    for (; x + 4 <= w; x += 4) {
      const __m128 a = _mm_loadu_ps(ux + x), b = _mm_loadu_ps(uy + x);
      _mm_storeu_ps(p[0] + x, _mm_mul_ps(a, a));
      _mm_storeu_ps(p[1] + x, _mm_mul_ps(a, b));
      _mm_storeu_ps(p[2] + x, _mm_mul_ps(b, b));
    }
    for (; x < w; ++x) {
      p[0][x] = ux[x] * ux[x];
      p[1][x] = ux[x] * uy[x];
      p[2][x] = uy[x] * uy[x];
    }
    double* out = row_sums(r);
    for (int c = 0; c < 3; ++c) {
      float* q = p[c];
      q[-1] = q[1];
      q[w] = q[w - 2];
      q -= 1;  // q[j] = the product at j - 1
      double* o = out + c * plane;
      for (int j = 0; j < width; j += 2)
        _mm_storeu_pd(o + j, _mm_add_pd(_mm_add_pd(Load2(q + j), Load2(q + j + 1)), Load2(q + j + 2)));
    }
  };

  compute_row(0);
  compute_row(1);
  {  // the column sums start with rows -1 (reflected: 1) and 0
    const double* r1 = row_sums(-1);
    const double* r0 = row_sums(0);
    for (size_t i = 0; i < 3 * plane; ++i) sum[i] = (0.0 + r1[i]) + r0[i];
  }
  const __m128 half = _mm_set1_ps(0.5f);
  for (int y = 0; y < h; ++y) {
    if (y >= 1 && y + 1 < h) compute_row(y + 1);
    const double* add = row_sums(y + 1);  // computed before row y - 1's sums leave the ring
    const double* sub = row_sums(y - 1);
    const std::uint8_t* flag = eflag.data() + static_cast<size_t>(y) * chunks;
    float* e = eig.ptr<float>(y);
    for (int j = 0; j < width; j += 4) {
      __m128 cov[3];
      for (int c = 0; c < 3; ++c) {
        double* sm = sum.data() + c * plane + j;
        const size_t o = c * plane + j;
        const __m128d lo = _mm_add_pd(_mm_loadu_pd(sm), _mm_loadu_pd(add + o));
        const __m128d hi = _mm_add_pd(_mm_loadu_pd(sm + 2), _mm_loadu_pd(add + o + 2));
        _mm_storeu_pd(sm, _mm_sub_pd(lo, _mm_loadu_pd(sub + o)));
        _mm_storeu_pd(sm + 2, _mm_sub_pd(hi, _mm_loadu_pd(sub + o + 2)));
        cov[c] = _mm_movelh_ps(_mm_cvtpd_ps(lo), _mm_cvtpd_ps(hi));
      }
      if (!flag[j / kChunk]) continue;
      // calcMinEigenVal: a = xx / 2, c = yy / 2, (a + c) - sqrt(xy^2 + (a - c)^2).
      const __m128 a = _mm_mul_ps(cov[0], half), c = _mm_mul_ps(cov[2], half), t = _mm_sub_ps(a, c);
      const __m128 r = _mm_add_ps(_mm_mul_ps(cov[1], cov[1]), _mm_mul_ps(t, t));
      const __m128 v = _mm_sub_ps(_mm_add_ps(a, c), _mm_sqrt_ps(r));
      if (j + 4 <= w) {
        _mm_storeu_ps(e + j, v);
      } else {
        alignas(16) float tmp[4];
        _mm_store_ps(tmp, v);
        for (int i = 0; j + i < w; ++i) e[j + i] = tmp[i];
      }
    }
  }
  return eig;
}

namespace {

// Calls f(x) for each x in [x0, x1) with m[x] != 0, skipping zero bytes 8 at a time.
template <typename F>
void ForEachFree(const std::uint8_t* m, int x0, int x1, F&& f) {
  int x = x0;
  while (x < x1) {
    if (x + 8 <= x1) {
      std::uint64_t v;
      std::memcpy(&v, m + x, 8);
      if (v == 0) {
        x += 8;
        continue;
      }
    }
    if (m[x]) f(x);
    ++x;
  }
}

struct Candidate {
  float score;
  int index;  // y * cols + x: OpenCV breaks ties by the score's address, the later one first
};

}  // namespace

std::vector<cv::Point2f> GoodFeaturesInMask(const cv::Mat& img, const cv::Mat& mask_in, int max_corners,
                                            double quality_level, double min_distance, double* scored_fraction) {
  CV_Assert(img.type() == CV_8UC1);
  std::vector<cv::Point2f> corners;
  if (img.empty()) return corners;
  cv::Mat mask = mask_in;
  if (mask.empty()) mask = cv::Mat(img.size(), CV_8UC1, cv::Scalar(255));
  CV_Assert(mask.type() == CV_8UC1 && mask.size() == img.size());
  // Scores where the NMS reads them: the free pixels and their 8 neighbours.
  cv::Mat need;
  cv::dilate(mask, need, cv::Mat());
  if (scored_fraction) *scored_fraction = cv::countNonZero(need) / static_cast<double>(need.total());
  const cv::Mat eig = MinEigenValWhere(img, need);
  const int w = img.cols, h = img.rows;

  // The best free score (cv::minMaxLoc with the mask; 0 when nothing is free).
  bool any_free = false;
  float best = 0.0f;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const float* e = eig.ptr<float>(y);
    ForEachFree(m, 0, w, [&](int x) {
      if (!any_free || e[x] > best) best = e[x];
      any_free = true;
    });
  }
  // cv::threshold(THRESH_TOZERO) compares in float.
  const float thresh = static_cast<float>(static_cast<double>(best) * quality_level);
  auto kept = [thresh](float v) { return v > thresh ? v : 0.0f; };

  // Local maxima of the thresholded score (cv::dilate, 3x3) at free pixels off the image edge.
  std::vector<Candidate> cand;
  for (int y = 1; y < h - 1; ++y) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const float* e = eig.ptr<float>(y);
    ForEachFree(m, 1, w - 1, [&](int x) {
      const float v = kept(e[x]);
      if (v == 0.0f) return;
      float mx = v;
      for (int dy = -1; dy <= 1; ++dy) {
        const float* r = eig.ptr<float>(y + dy);
        for (int dx = -1; dx <= 1; ++dx) mx = std::max(mx, kept(r[x + dx]));
      }
      if (v == mx) cand.push_back({v, y * w + x});
    });
  }
  std::sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) {
    return a.score != b.score ? a.score > b.score : a.index > b.index;
  });

  const size_t limit = max_corners > 0 ? static_cast<size_t>(max_corners) : cand.size();
  if (min_distance < 1.0) {
    for (size_t i = 0; i < cand.size() && corners.size() < limit; ++i)
      corners.emplace_back(static_cast<float>(cand[i].index % w), static_cast<float>(cand[i].index / w));
    return corners;
  }
  // Greedy min-distance selection on a grid of cvRound(min_distance) cells, as OpenCV does it
  // (same float distance, strict comparison).
  const int cell = cvRound(min_distance);
  const int gw = (w + cell - 1) / cell, gh = (h + cell - 1) / cell;
  const double d2 = min_distance * min_distance;
  std::vector<std::vector<cv::Point2f>> grid(static_cast<size_t>(gw) * gh);
  for (size_t i = 0; i < cand.size() && corners.size() < limit; ++i) {
    const int x = cand[i].index % w, y = cand[i].index / w;
    const int cx = x / cell, cy = y / cell;
    bool good = true;
    for (int yy = std::max(0, cy - 1); good && yy <= std::min(gh - 1, cy + 1); ++yy)
      for (int xx = std::max(0, cx - 1); good && xx <= std::min(gw - 1, cx + 1); ++xx)
        for (const cv::Point2f& q : grid[static_cast<size_t>(yy) * gw + xx]) {
          const float dx = x - q.x, dy = y - q.y;
          if (dx * dx + dy * dy < d2) {
            good = false;
            break;
          }
        }
    if (!good) continue;
    const cv::Point2f p(static_cast<float>(x), static_cast<float>(y));
    grid[static_cast<size_t>(cy) * gw + cx].push_back(p);
    corners.push_back(p);
  }
  return corners;
}

}  // namespace dkvins::frontend
