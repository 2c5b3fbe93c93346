#include "frontend/min_eigen_val.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <opencv2/imgproc.hpp>

// OpenCV 4's cornerMinEigenVal: Sobel 3x3 scaled by 1 / ((1 << (3 - 1)) * block 3 * 255); the
// products dx^2, dx dy, dy^2 summed over 3x3 (BORDER_REFLECT_101) by boxFilter in double: each
// row's three neighbours left to right, then a running sum down each column (the new row added,
// the sum rounded to float, the oldest row subtracted); then the smaller eigenvalue in float.
// The sums are not always exact (Sobel's fused multiply-adds leave residues of ~1e-11 where a
// gradient cancels), so the order is OpenCV's: the running sums cover every row and column, and
// only the rounding and the eigenvalue are skipped where nothing needs them.
// The loops are plain C++ in that order; the compiler vectorizes them (AVX2 where the CPU has it,
// a clone per target) without changing a result: no reassociation, no fused multiply-add
// (-ffp-contract=off in CMakeLists.txt), and IEEE sqrt.
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define DKVINS_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define DKVINS_VECTOR_CLONES
#endif

namespace dkvins::frontend {
namespace {

constexpr int kChunk = 8;  // pixels per chunk: a chunk's scores are finished when one of them is needed

// A byte per chunk of each row: whether any need pixel lies in it.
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

// One row's products as doubles in prod (3 planes of `plane`, pixel x at x + 1, one reflected
// pixel a side), and their 3x1 sums in out (3 planes, pixel x at x) for x < width.
DKVINS_VECTOR_CLONES
void RowSums(const float* __restrict ux, const float* __restrict uy, int w, int width, size_t plane,
             double* __restrict prod, double* __restrict out) {
  double* __restrict p0 = prod + 1;
  double* __restrict p1 = prod + plane + 1;
  double* __restrict p2 = prod + 2 * plane + 1;
  for (int x = 0; x < w; ++x) {
    p0[x] = static_cast<double>(ux[x] * ux[x]);
    p1[x] = static_cast<double>(ux[x] * uy[x]);
    p2[x] = static_cast<double>(uy[x] * uy[x]);
  }
  for (int c = 0; c < 3; ++c) {
    double* __restrict q = prod + c * plane;  // q[j] = the product at j - 1
    q[0] = q[2];
    q[w + 1] = q[w - 1];
    double* __restrict o = out + c * plane;
    for (int j = 0; j < width; ++j) o[j] = (q[j] + q[j + 1]) + q[j + 2];
  }
}

// The column sums' step over [j0, j1): the new row added, the oldest subtracted.
DKVINS_VECTOR_CLONES
void ColumnStep(double* __restrict sum, const double* __restrict add, const double* __restrict sub, size_t plane,
                int j0, int j1) {
  for (int c = 0; c < 3; ++c) {
    double* __restrict s = sum + c * plane;
    const double* __restrict a = add + c * plane;
    const double* __restrict b = sub + c * plane;
    for (int j = j0; j < j1; ++j) s[j] = (s[j] + a[j]) - b[j];
  }
}

// The same step, with the scores of [j0, j1) (e: the row's scores, pixel x at x; cov: scratch of
// 3 x (j1 - j0) floats).
DKVINS_VECTOR_CLONES
void ColumnStepScored(double* __restrict sum, const double* __restrict add, const double* __restrict sub,
                      size_t plane, int j0, int j1, float* __restrict cov, float* __restrict e) {
  const int n = j1 - j0;
  for (int c = 0; c < 3; ++c) {
    double* __restrict s = sum + c * plane + j0;
    const double* __restrict a = add + c * plane + j0;
    const double* __restrict b = sub + c * plane + j0;
    float* __restrict f = cov + c * n;
    for (int j = 0; j < n; ++j) {
      const double s0 = s[j] + a[j];
      f[j] = static_cast<float>(s0);
      s[j] = s0 - b[j];
    }
  }
  const float* __restrict xx = cov;
  const float* __restrict xy = cov + n;
  const float* __restrict yy = cov + 2 * n;
  float* __restrict out = e + j0;
  for (int j = 0; j < n; ++j) {  // calcMinEigenVal
    const float a = xx[j] * 0.5f, c = yy[j] * 0.5f, t = a - c;
    out[j] = (a + c) - std::sqrt(xy[j] * xy[j] + t * t);
  }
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
  const double scale = 1.0 / (4.0 * 3.0 * 255.0);
  cv::Mat dx, dy;
  cv::Sobel(img, dx, CV_32F, 1, 0, 3, scale, 0, cv::BORDER_DEFAULT);
  cv::Sobel(img, dy, CV_32F, 0, 1, 3, scale, 0, cv::BORDER_DEFAULT);
  eig.create(img.size(), CV_32FC1);

  const int chunks = (w + kChunk - 1) / kChunk, width = chunks * kChunk;
  const size_t plane = static_cast<size_t>(width) + 4;
  const std::vector<std::uint8_t> eflag = ChunkFlags(need, chunks);
  // The row sums of three rows (a ring), the column sums, scratch.
  std::vector<double> prod(3 * plane, 0.0), ring(9 * plane, 0.0), sum(3 * plane, 0.0);
  std::vector<float> cov(3 * static_cast<size_t>(width));
  auto row_sums = [&](int r) {  // row r's sums, r reflected into the image
    r = r < 0 ? -r : (r >= h ? 2 * h - 2 - r : r);
    return ring.data() + 3 * plane * (r % 3);
  };
  auto compute_row = [&](int r) {
    RowSums(dx.ptr<float>(r), dy.ptr<float>(r), w, width, plane, prod.data(), row_sums(r));
  };
  compute_row(0);
  compute_row(1);
  {  // the column sums start with rows -1 (reflected: 1) and 0
    const double* r1 = row_sums(-1);
    const double* r0 = row_sums(0);
    for (size_t i = 0; i < 3 * plane; ++i) sum[i] = (0.0 + r1[i]) + r0[i];
  }
  for (int y = 0; y < h; ++y) {
    if (y >= 1 && y + 1 < h) compute_row(y + 1);
    const double* add = row_sums(y + 1);  // computed before row y - 1's sums leave the ring
    const double* sub = row_sums(y - 1);
    const std::uint8_t* flag = eflag.data() + static_cast<size_t>(y) * chunks;
    float* e = eig.ptr<float>(y);
    for (int k = 0; k < chunks;) {  // runs of chunks with the same flag
      int end = k + 1;
      while (end < chunks && flag[end] == flag[k]) ++end;
      const int j0 = k * kChunk, j1 = end * kChunk;
      if (!flag[k]) {
        ColumnStep(sum.data(), add, sub, plane, j0, j1);
      } else {
        const int jw = std::min(j1, w);  // the scored part inside the image
        ColumnStepScored(sum.data(), add, sub, plane, j0, jw, cov.data(), e);
        if (jw < j1) ColumnStep(sum.data(), add, sub, plane, jw, j1);
      }
      k = end;
    }
  }
  return eig;
}

}  // namespace dkvins::frontend
