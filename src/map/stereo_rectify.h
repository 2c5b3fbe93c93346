// Rectification of a calibrated stereo pair (radial-tangential or undistorted cameras) into a
// common pinhole camera, optionally scaled (0.5: half resolution), with cv::stereoRectify.
// The rectified left camera is the map's training camera: T_B_C is its pose in the body.
#pragma once
#include <opencv2/core.hpp>

#include "camera/camera.h"
#include "map/image.h"
#include "map/view.h"

namespace dkvins::map {

struct StereoRectifier {
  Pinhole pinhole;      // rectified left (and right) camera at the output scale
  double baseline = 0;  // m, right camera at +baseline along the rectified x axis
  SE3 T_B_C;            // rectified left camera -> body
  cv::Size out_size;
  cv::Mat left_map1, left_map2, right_map1, right_map2;  // full resolution, then area-resized
};

// Throws ConfigError for camera models it cannot rectify (equidistant) or a bad scale.
StereoRectifier MakeStereoRectifier(const CameraCalibration& left, const CameraCalibration& right, double scale);
// Remaps 8-bit grey images into the rectified cameras (a rectifier without maps copies them:
// the pair is already rectified, e.g. in tests).
void RectifyPair(const StereoRectifier& r, const cv::Mat& left, const cv::Mat& right, cv::Mat* left_out,
                 cv::Mat* right_out);

// 8-bit grey / BGR cv::Mat <-> Image in [0, 1].
Image ImageFromMat(const cv::Mat& m);
cv::Mat MatFromImage(const Image& img);  // clamped, rounded, 8-bit (1 or 3 channels)

}  // namespace dkvins::map
