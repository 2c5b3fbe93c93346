#include "frontend/opencv_extractors.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::frontend {

std::vector<int> SpreadKeypoints(const std::vector<cv::KeyPoint>& keypoints, cv::Size image_size, int budget,
                                 int cell_px, double min_separation_px) {
  const int n = static_cast<int>(keypoints.size());
  std::vector<int> out;
  if (budget <= 0 || n == 0 || image_size.width <= 0 || image_size.height <= 0) return out;
  if (cell_px <= 0) {
    const double area = static_cast<double>(image_size.width) * image_size.height;
    cell_px = std::max(8, static_cast<int>(std::sqrt(area * 4.0 / budget)));
  }
  const int gx = (image_size.width + cell_px - 1) / cell_px, gy = (image_size.height + cell_px - 1) / cell_px;
  std::vector<std::vector<int>> cells(static_cast<size_t>(gx) * gy);
  for (int i = 0; i < n; ++i) {
    const cv::Point2f& p = keypoints[i].pt;
    const int cx = std::clamp(static_cast<int>(p.x / cell_px), 0, gx - 1);
    const int cy = std::clamp(static_cast<int>(p.y / cell_px), 0, gy - 1);
    cells[static_cast<size_t>(cy) * gx + cx].push_back(i);
  }
  // Ties broken by geometry before index, so that the choice does not depend on the order in
  // which a multi-threaded detector returned its keypoints.
  auto better = [&](int a, int b) {
    const cv::KeyPoint &ka = keypoints[a], &kb = keypoints[b];
    if (ka.response != kb.response) return ka.response > kb.response;
    if (ka.pt.y != kb.pt.y) return ka.pt.y < kb.pt.y;
    if (ka.pt.x != kb.pt.x) return ka.pt.x < kb.pt.x;
    if (ka.size != kb.size) return ka.size < kb.size;
    if (ka.angle != kb.angle) return ka.angle < kb.angle;
    return a < b;
  };
  size_t deepest = 0;
  for (auto& c : cells) {
    std::sort(c.begin(), c.end(), better);
    deepest = std::max(deepest, c.size());
  }
  out.reserve(std::min(n, budget));
  // Kept points per cell, for the separation test (cells are >= 8 px > separation is not
  // assumed: the test scans as many neighbouring cells as needed).
  std::vector<std::vector<cv::Point2f>> kept(cells.size());
  const int reach = min_separation_px > 0 ? static_cast<int>(std::ceil(min_separation_px / cell_px)) : 0;
  const double sep2 = min_separation_px * min_separation_px;
  auto separated = [&](const cv::Point2f& p) {
    if (min_separation_px <= 0) return true;
    const int cx = std::clamp(static_cast<int>(p.x / cell_px), 0, gx - 1);
    const int cy = std::clamp(static_cast<int>(p.y / cell_px), 0, gy - 1);
    for (int y = std::max(0, cy - reach); y <= std::min(gy - 1, cy + reach); ++y)
      for (int x = std::max(0, cx - reach); x <= std::min(gx - 1, cx + reach); ++x)
        for (const cv::Point2f& q : kept[static_cast<size_t>(y) * gx + x]) {
          const double dx = p.x - q.x, dy = p.y - q.y;
          if (dx * dx + dy * dy < sep2) return false;
        }
    return true;
  };
  std::vector<int> round;
  for (size_t rank = 0; rank < deepest && static_cast<int>(out.size()) < budget; ++rank) {
    round.clear();
    for (const auto& c : cells)
      if (rank < c.size()) round.push_back(c[rank]);
    std::sort(round.begin(), round.end(), better);
    for (int i : round) {
      if (static_cast<int>(out.size()) >= budget) break;
      const cv::Point2f& p = keypoints[i].pt;
      if (!separated(p)) continue;
      const int cx = std::clamp(static_cast<int>(p.x / cell_px), 0, gx - 1);
      const int cy = std::clamp(static_cast<int>(p.y / cell_px), 0, gy - 1);
      kept[static_cast<size_t>(cy) * gx + cx].push_back(p);
      out.push_back(i);
    }
  }
  return out;
}

OpenCvExtractor::OpenCvExtractor(const std::string& kind, const DescriptorOptions& o) : kind_(kind), bucket_px_(o.bucket_px), separation_px_(o.min_separation_px) {
  const std::string err = o.Check();
  if (!err.empty()) throw ConfigError("OpenCvExtractor: " + err);
  if (kind == "orb") {
    // edgeThreshold = patch size (OpenCV's advice: keypoints closer to the border get no descriptor).
    budget_ = o.orb_features;
    detector_ = cv::ORB::create(o.orb_features * o.orb_detect_factor, static_cast<float>(o.orb_scale_factor), o.orb_levels, o.orb_patch_size,
                                0, o.orb_wta_k, cv::ORB::HARRIS_SCORE, o.orb_patch_size, o.orb_fast_threshold);
  } else if (kind == "sift") {
    budget_ = o.sift_features;  // the detector keeps all; the cap applies after spreading
    detector_ = cv::SIFT::create(0, o.sift_octave_layers, o.sift_contrast_threshold, o.sift_edge_threshold,
                                 o.sift_sigma);
  } else if (kind == "akaze") {
    detector_ = cv::AKAZE::create(cv::AKAZE::DESCRIPTOR_MLDB, 0, 3, static_cast<float>(o.akaze_threshold),
                                  o.akaze_octaves, o.akaze_octave_layers, cv::KAZE::DIFF_PM_G2);
  } else {
    throw ConfigError(fmt::format("OpenCvExtractor: unknown kind '{}' (known: orb, sift, akaze)", kind));
  }
}

DescriptorType OpenCvExtractor::descriptor_type() const {
  return kind_ == "sift" ? DescriptorType::kFloat : DescriptorType::kBinary;
}

ExtractedFeatures OpenCvExtractor::Extract(const cv::Mat& gray, int max_features, const cv::Mat& mask) {
  if (gray.empty()) throw DataError(fmt::format("{} extractor: empty image", kind_));
  if (gray.type() != CV_8UC1)
    throw DataError(fmt::format("{} extractor: image must be 8-bit single channel, got OpenCV type {}", kind_, gray.type()));
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != gray.size()))
    throw DataError(fmt::format("{} extractor: mask is {}x{} type {}, expected {}x{} CV_8U", kind_, mask.cols, mask.rows,
                                mask.type(), gray.cols, gray.rows));
  ExtractedFeatures out;
  out.type = descriptor_type();
  out.image_size = gray.size();
  if (max_features <= 0) {
    out.descriptors = cv::Mat(0, 0, out.type == DescriptorType::kFloat ? CV_32F : CV_8U);
    return out;
  }
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  detector_->detectAndCompute(gray, mask, kps, desc);
  const int budget = budget_ > 0 ? std::min(budget_, max_features) : max_features;
  const std::vector<int> pick = SpreadKeypoints(kps, gray.size(), budget, bucket_px_, separation_px_);
  out.keypoints.reserve(pick.size());
  out.descriptors.create(static_cast<int>(pick.size()), desc.cols, desc.type());
  for (size_t r = 0; r < pick.size(); ++r) {
    out.keypoints.push_back(kps[pick[r]]);
    desc.row(pick[r]).copyTo(out.descriptors.row(static_cast<int>(r)));
  }
  if (out.type == DescriptorType::kFloat && !out.descriptors.empty()) {
    // L2-normalize rows (the interface contract for float descriptors).
    for (int r = 0; r < out.descriptors.rows; ++r) {
      cv::Mat row = out.descriptors.row(r);
      const double nrm = cv::norm(row, cv::NORM_L2);
      if (nrm > 0) row *= 1.0 / nrm;
    }
  }
  return out;
}

}  // namespace dkvins::frontend
