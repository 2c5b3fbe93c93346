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
  const size_t plane = static_cast<size_t>(width) + 4;  // per channel: 1 reflected pixel a side, padding
  const std::vector<std::uint8_t> eflag = ChunkFlags(need, chunks);
  // One row's products as doubles (3 planes, pixel x at x + 1), the row sums of three rows (a
  // ring) and the column sums.
  std::vector<double> prod(3 * plane, 0.0), ring(9 * plane, 0.0), sum(3 * plane, 0.0);
  auto row_sums = [&](int r) {  // row r's sums, r reflected into the image
    r = r < 0 ? -r : (r >= h ? 2 * h - 2 - r : r);
    return ring.data() + 3 * plane * (r % 3);
  };
  auto compute_row = [&](int r) {
    const float* ux = dx.ptr<float>(r);
    const float* uy = dy.ptr<float>(r);
    double* p0 = prod.data() + 1;
    double* p1 = p0 + plane;
    double* p2 = p1 + plane;
    int x = 0;
    for (; x + 4 <= w; x += 4) {
      const __m128 a = _mm_loadu_ps(ux + x), b = _mm_loadu_ps(uy + x);
      const __m128 xx = _mm_mul_ps(a, a), xy = _mm_mul_ps(a, b), yy = _mm_mul_ps(b, b);
      _mm_storeu_pd(p0 + x, _mm_cvtps_pd(xx));
      _mm_storeu_pd(p0 + x + 2, _mm_cvtps_pd(_mm_movehl_ps(xx, xx)));
      _mm_storeu_pd(p1 + x, _mm_cvtps_pd(xy));
      _mm_storeu_pd(p1 + x + 2, _mm_cvtps_pd(_mm_movehl_ps(xy, xy)));
      _mm_storeu_pd(p2 + x, _mm_cvtps_pd(yy));
      _mm_storeu_pd(p2 + x + 2, _mm_cvtps_pd(_mm_movehl_ps(yy, yy)));
    }
    for (; x < w; ++x) {
      p0[x] = static_cast<double>(ux[x] * ux[x]);
      p1[x] = static_cast<double>(ux[x] * uy[x]);
      p2[x] = static_cast<double>(uy[x] * uy[x]);
    }
    double* out = row_sums(r);
    for (int c = 0; c < 3; ++c) {
      double* q = prod.data() + c * plane;  // q[j] = the product at j - 1
      q[0] = q[2];
      q[w + 1] = q[w - 1];
      double* o = out + c * plane;
      for (int j = 0; j < width; j += 2)
        _mm_storeu_pd(o + j, _mm_add_pd(_mm_add_pd(_mm_loadu_pd(q + j), _mm_loadu_pd(q + j + 1)),
                                        _mm_loadu_pd(q + j + 2)));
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
    for (int k = 0; k < chunks; ++k) {
      const int j0 = k * kChunk;
      if (!flag[k]) {  // the running sums only
        for (int c = 0; c < 3; ++c) {
          double* sm = sum.data() + c * plane + j0;
          const double* ad = add + c * plane + j0;
          const double* sb = sub + c * plane + j0;
          for (int j = 0; j < kChunk; j += 2)
            _mm_storeu_pd(sm + j, _mm_sub_pd(_mm_add_pd(_mm_loadu_pd(sm + j), _mm_loadu_pd(ad + j)),
                                             _mm_loadu_pd(sb + j)));
        }
        continue;
      }
      for (int j = j0; j < j0 + kChunk; j += 4) {
        __m128 cov[3];
        for (int c = 0; c < 3; ++c) {
          double* sm = sum.data() + c * plane + j;
          const double* ad = add + c * plane + j;
          const double* sb = sub + c * plane + j;
          const __m128d lo = _mm_add_pd(_mm_loadu_pd(sm), _mm_loadu_pd(ad));
          const __m128d hi = _mm_add_pd(_mm_loadu_pd(sm + 2), _mm_loadu_pd(ad + 2));
          _mm_storeu_pd(sm, _mm_sub_pd(lo, _mm_loadu_pd(sb)));
          _mm_storeu_pd(sm + 2, _mm_sub_pd(hi, _mm_loadu_pd(sb + 2)));
          cov[c] = _mm_movelh_ps(_mm_cvtpd_ps(lo), _mm_cvtpd_ps(hi));
        }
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
  }
  return eig;
}

namespace {

// Calls f(x) for each x in [x0, x1) with m[x] != 0, 16 mask bytes at a time.
template <typename F>
void ForEachFree(const std::uint8_t* m, int x0, int x1, F&& f) {
  const __m128i zero = _mm_setzero_si128();
  int x = x0;
  for (; x + 16 <= x1; x += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(m + x));
    unsigned bits = ~static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, zero))) & 0xFFFFu;
    while (bits) {
      f(x + __builtin_ctz(bits));
      bits &= bits - 1;
    }
  }
  for (; x < x1; ++x)
    if (m[x]) f(x);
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
  const size_t stride = eig.step1();
  for (int y = 1; y < h - 1; ++y) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const float* e = eig.ptr<float>(y);
    ForEachFree(m, 1, w - 1, [&](int x) {
      const float v = kept(e[x]);
      if (v == 0.0f) return;
      // A local maximum of the thresholded scores over 3x3 (cv::dilate): no neighbour above v.
      const float* up = e - stride;
      const float* dn = e + stride;
      if (kept(up[x - 1]) > v || kept(up[x]) > v || kept(up[x + 1]) > v || kept(e[x - 1]) > v ||
          kept(e[x + 1]) > v || kept(dn[x - 1]) > v || kept(dn[x]) > v || kept(dn[x + 1]) > v)
        return;
      cand.push_back({v, y * w + x});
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
