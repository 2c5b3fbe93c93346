// dkvins' own pyramidal Lucas-Kanade (Bouguet, "Pyramidal implementation of the Lucas Kanade
// feature tracker", 2000): the role of cv::calcOpticalFlowPyrLK with OPTFLOW_USE_INITIAL_FLOW and
// no error output, on the pyramids of cv::buildOpticalFlowPyramid (BuildLkPyramid, lk_flow.h).
// Same fixed-point units as OpenCV 4 (bilinear weights of 14 bits, intensities x32, Scharr
// derivatives), so that its minimum-eigenvalue threshold and termination mean the same; the window
// sums are exact integers, hence the same bits from every kernel (AVX2 or portable) and thread.
#pragma once
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace dkvins::frontend {

// Which window kernels run: kAuto takes AVX2 where the CPU has it, else the portable C++ ones.
// kPortable and kAvx2 are for tests and benchmarks (kAvx2 on a CPU without it: kPortable).
enum class LkKernels { kAuto, kPortable, kAvx2 };
bool LkAvx2Available();

struct LkParams {
  int window = 21;                // px, odd: the square window of every level
  int max_level = 3;              // coarsest level searched (clamped to the pyramids' levels)
  int max_iterations = 30;        // Gauss-Newton iterations per level (OpenCV clamps to [0, 100])
  double epsilon = 0.01;          // px: a level stops when the step is at most this long
  float min_eig_threshold = 1e-4f;  // smallest eigenvalue of the gradient matrix / window area,
                                    // in OpenCV's units ((Scharr / 32)^2 per pixel / 2^20 x 32^2)
};

// Follows each point from[k] of from_pyr into to_pyr, starting at (*to)[k] (the initial flow) and
// leaving the result there. Returns status 1 per point, 0 when the point's window left the image
// or its gradient matrix failed the eigenvalue test at level 0 (coarser failures keep the
// level's start, as OpenCV does). Pyramids: cv::buildOpticalFlowPyramid's layout, CV_8UC1 levels
// with a border of at least `window` (made when missing); from_pyr's derivatives are used when
// present, computed otherwise. Throws std::invalid_argument on other image types or sizes.
std::vector<uint8_t> TrackLkPyramid(const std::vector<cv::Mat>& from_pyr, const std::vector<cv::Mat>& to_pyr,
                                    const std::vector<cv::Point2f>& from, std::vector<cv::Point2f>* to,
                                    const LkParams& params, LkKernels kernels = LkKernels::kAuto);

}  // namespace dkvins::frontend
