#include "pipeline/landmark_map.h"

#include <cmath>

namespace dkvins::pipeline {

bool ColourAt(const cv::Mat& image, const Vec2& uv, io::ColoredPoint* c) {
  if (image.empty() || !uv.allFinite()) return false;
  const int x = static_cast<int>(std::lround(uv.x())), y = static_cast<int>(std::lround(uv.y()));
  if (x < 0 || y < 0 || x >= image.cols || y >= image.rows) return false;
  auto to8 = [&](double v) { return static_cast<std::uint8_t>(image.depth() == CV_16U ? v / 257.0 : v); };
  const int channels = image.channels();
  if (image.depth() != CV_8U && image.depth() != CV_16U) return false;
  if (channels == 1) {
    const double v = image.depth() == CV_8U ? image.at<std::uint8_t>(y, x) : image.at<std::uint16_t>(y, x);
    c->r = c->g = c->b = to8(v);
    return true;
  }
  if (channels != 3 && channels != 4) return false;
  double bgr[3];
  for (int k = 0; k < 3; ++k)
    bgr[k] = image.depth() == CV_8U ? image.ptr<std::uint8_t>(y)[x * channels + k]
                                    : image.ptr<std::uint16_t>(y)[x * channels + k];
  c->b = to8(bgr[0]);
  c->g = to8(bgr[1]);
  c->r = to8(bgr[2]);
  return true;
}

void LandmarkMap::Add(const KeyframeData& kd, const cv::Mat& image) {
  for (const KeyframeFeature& f : kd.features) {
    if (!f.has_point || !f.p_W.allFinite()) continue;
    auto [it, fresh] = points_.try_emplace(f.id);
    Entry& e = it->second;
    e.point.p_W = f.p_W;  // the newest estimate
    if (!e.coloured) e.coloured = ColourAt(image, f.uv0, &e.point);
    if (fresh && !e.coloured) e.point.r = e.point.g = e.point.b = 255;
  }
}

std::vector<io::ColoredPoint> LandmarkMap::Points() const {
  std::vector<io::ColoredPoint> out;
  out.reserve(points_.size());
  for (const auto& [id, e] : points_) out.push_back(e.point);
  return out;
}

}  // namespace dkvins::pipeline
