#include "map/seeding.h"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "core/error.h"

namespace dkvins::map {

std::string SeedOptions::Check() const {
  if (grid_step < 1) return "seed grid_step must be >= 1";
  if (num_disparities < 16 || num_disparities % 16 != 0) return "seed num_disparities must be a multiple of 16";
  if (block_size < 1 || block_size % 2 == 0) return "seed block_size must be odd";
  if (!(min_depth > 0 && max_depth > min_depth)) return "seed depths must satisfy 0 < min_depth < max_depth";
  if (!(initial_opacity > 0 && initial_opacity < 1)) return "seed initial_opacity must be in (0, 1)";
  if (!(size_factor > 0)) return "seed size_factor must be > 0";
  return "";
}

cv::Mat StereoDisparity(const cv::Mat& left, const cv::Mat& right, const SeedOptions& o) {
  if (left.empty() || right.empty() || left.size() != right.size() || left.type() != CV_8UC1 ||
      right.type() != CV_8UC1)
    throw Error("map seeding: the stereo pair must be two 8-bit grey images of one size");
  const int b = o.block_size;
  cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(0, o.num_disparities, b, 8 * b * b, 32 * b * b, 1, 63, 10,
                                                         100, 2, cv::StereoSGBM::MODE_SGBM);
  // SGBM leaves the first num_disparities columns empty; padding both images on the left lets
  // it match those pixels whose true disparity is at most their column.
  const int pad = o.num_disparities;
  cv::Mat l, r, fixed, disparity;
  cv::copyMakeBorder(left, l, 0, 0, pad, 0, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::copyMakeBorder(right, r, 0, 0, pad, 0, cv::BORDER_CONSTANT, cv::Scalar(0));
  sgbm->compute(l, r, fixed);
  fixed(cv::Rect(pad, 0, left.cols, left.rows)).convertTo(disparity, CV_32F, 1.0 / 16.0);  // 4 fractional bits
  return disparity;
}

namespace {

bool Explained(const SeedInput& in, const SeedOptions& o, int x, int y) {
  if (!in.coverage || !in.rendered) return false;
  if (in.coverage->at(0, y, x) < o.coverage_threshold) return false;
  for (int c = 0; c < in.image->channels; ++c)
    if (std::abs(in.rendered->at(c, y, x) - in.image->at(c, y, x)) > o.error_threshold) return false;
  return true;
}

}  // namespace

std::vector<Gaussian> SeedFromStereo(const SeedInput& in, const SeedOptions& o) {
  if (const std::string err = o.Check(); !err.empty()) throw ConfigError("map seeding options: " + err);
  if (!in.disparity || !in.image || in.disparity->type() != CV_32F || in.disparity->cols != in.image->width ||
      in.disparity->rows != in.image->height)
    throw Error("map seeding: disparity and image must be given and have the same size");
  const Pinhole& k = in.pinhole;
  const int step = o.grid_step;
  const int gw = (in.image->width + step - 1) / step, gh = (in.image->height + step - 1) / step;
  std::vector<Vec3> p_C(size_t(gw) * gh);
  std::vector<char> valid(p_C.size(), 0);
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx) {
      const int x = gx * step, y = gy * step;
      const float d = in.disparity->at<float>(y, x);
      if (!(d >= o.min_disparity)) continue;
      const double z = k.fx * in.baseline / d;
      if (z < o.min_depth || z > o.max_depth) continue;
      p_C[gy * gw + gx] = Vec3((x - k.cx) / k.fx * z, (y - k.cy) / k.fy * z, z);
      valid[gy * gw + gx] = 1;
    }
  std::vector<Gaussian> seeds;
  for (int gy = 0; gy < gh; ++gy)
    for (int gx = 0; gx < gw; ++gx) {
      const int i = gy * gw + gx, x = gx * step, y = gy * step;
      if (!valid[i] || Explained(in, o, x, y)) continue;
      const double footprint = step * p_C[i].z() / k.fx;  // grid spacing on a fronto-parallel surface
      // Neighbours on the same surface (depth within max_relative_depth_step); a seed without two
      // of them is an SGBM outlier or sits on a depth edge and is skipped.
      std::vector<double> dist;
      const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
      for (const auto& d : nb) {
        const int nx = gx + d[0], ny = gy + d[1];
        if (nx < 0 || ny < 0 || nx >= gw || ny >= gh || !valid[ny * gw + nx]) continue;
        const Vec3& q = p_C[ny * gw + nx];
        if (std::abs(q.z() - p_C[i].z()) > o.max_relative_depth_step * p_C[i].z()) continue;
        dist.push_back((q - p_C[i]).norm());
      }
      if (dist.size() < 2) continue;
      std::sort(dist.begin(), dist.end());
      const double median = 0.5 * (dist[(dist.size() - 1) / 2] + dist[dist.size() / 2]);
      const double scale = std::clamp(median, 0.5 * footprint, o.max_neighbour_ratio * footprint);
      Gaussian g = MakeGaussian(in.T_W_C * p_C[i], o.size_factor * scale, o.initial_opacity, 0.0);
      for (int c = 0; c < in.image->channels; ++c) g.p[kColour + c] = in.image->at(c, y, x);
      g.seed_keyframe = in.keyframe;
      seeds.push_back(g);
    }
  return seeds;
}

}  // namespace dkvins::map
