// The landmarks of a run's final map, for OUT/landmarks.ply: every feature that had an estimated
// world point in a keyframe (KeyframeData), at the newest estimate handed on (keyframes
// leave the window oldest first; the window's keyframes are added at the end), coloured by the
// intensity of the keyframe image at its first observation that has an image (a grey image gives
// r = g = b; a BGR image its colour; no image at all, as for feature-track input: 255).
// The points are in the odometry frame (the frame of trajectory.tum, not of trajectory_loop.tum).
#pragma once
#include <map>
#include <vector>

#include <opencv2/core.hpp>

#include "backend/estimator.h"
#include "io/landmark_ply.h"

namespace dkvins::pipeline {

class LandmarkMap {
 public:
  // image: the keyframe's left image (empty when not kept).
  void Add(const KeyframeData& kd, const cv::Mat& image);
  std::vector<io::ColoredPoint> Points() const;  // by feature id
  size_t size() const { return points_.size(); }

 private:
  struct Entry {
    io::ColoredPoint point;
    bool coloured = false;
  };
  std::map<FeatureId, Entry> points_;
};

// Colour of image at pixel uv (nearest pixel; 8- or 16-bit, 1 or 3 channels, BGR); false when uv
// is outside or the image is empty.
bool ColourAt(const cv::Mat& image, const Vec2& uv, io::ColoredPoint* c);

}  // namespace dkvins::pipeline
