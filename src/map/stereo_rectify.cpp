#include "map/stereo_rectify.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace dkvins::map {
namespace {

cv::Mat CameraMatrix(const CameraIntrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

cv::Mat Distortion(const CameraIntrinsics& k) {
  if (k.distortion == DistortionModel::kNone) return cv::Mat::zeros(1, 4, CV_64F);
  if (k.distortion != DistortionModel::kRadialTangential)
    throw ConfigError("map: stereo rectification supports radial-tangential or undistorted cameras, not " +
                      ToString(k.distortion));
  cv::Mat d(1, 4, CV_64F);
  for (int i = 0; i < 4; ++i) d.at<double>(i) = k.coeffs.at(i);
  return d;
}

}  // namespace

StereoRectifier MakeStereoRectifier(const CameraCalibration& left, const CameraCalibration& right, double scale) {
  if (!(scale > 0 && scale <= 1)) throw ConfigError("map: image scale must be in (0, 1]");
  const CameraIntrinsics& kl = left.camera.intrinsics();
  const CameraIntrinsics& kr = right.camera.intrinsics();
  if (kl.width != kr.width || kl.height != kr.height) throw ConfigError("map: stereo cameras differ in resolution");
  // p_right = T_Cr_Cl p_left
  const SE3 T_Cr_Cl = right.T_B_C.Inverse() * left.T_B_C;
  cv::Mat R(3, 3, CV_64F), t(3, 1, CV_64F);
  const Mat3 Re = T_Cr_Cl.R();
  for (int i = 0; i < 3; ++i) {
    t.at<double>(i) = T_Cr_Cl.t()[i];
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = Re(i, j);
  }
  const cv::Size in(kl.width, kl.height);
  const cv::Size out(static_cast<int>(std::lround(kl.width * scale)), static_cast<int>(std::lround(kl.height * scale)));
  cv::Mat R1, R2, P1, P2, Q;
  // Rectified at full resolution (alpha 0: only valid pixels), then area-downsampled: pixel
  // centres map as u_out = (u_in + 0.5) * s - 0.5.
  cv::stereoRectify(CameraMatrix(kl), Distortion(kl), CameraMatrix(kr), Distortion(kr), in, R, t, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0, in);
  StereoRectifier r;
  r.out_size = out;
  const double sx = double(out.width) / in.width, sy = double(out.height) / in.height;
  r.pinhole = {P1.at<double>(0, 0) * sx, P1.at<double>(1, 1) * sy, (P1.at<double>(0, 2) + 0.5) * sx - 0.5,
               (P1.at<double>(1, 2) + 0.5) * sy - 0.5, out.width, out.height};
  r.baseline = -P2.at<double>(0, 3) / P2.at<double>(0, 0);
  Mat3 R1e;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R1e(i, j) = R1.at<double>(i, j);
  r.T_B_C = left.T_B_C * SE3(Mat3(R1e.transpose()), Vec3::Zero());  // x_rect = R1 x_left
  cv::initUndistortRectifyMap(CameraMatrix(kl), Distortion(kl), R1, P1, in, CV_16SC2, r.left_map1, r.left_map2);
  cv::initUndistortRectifyMap(CameraMatrix(kr), Distortion(kr), R2, P2, in, CV_16SC2, r.right_map1, r.right_map2);
  return r;
}

void RectifyPair(const StereoRectifier& r, const cv::Mat& left, const cv::Mat& right, cv::Mat* left_out,
                 cv::Mat* right_out) {
  if (r.left_map1.empty()) {  // no maps: the pair is already rectified at the output size
    *left_out = left.clone();
    if (right_out && !right.empty()) *right_out = right.clone();
    return;
  }
  cv::Mat full;
  cv::remap(left, full, r.left_map1, r.left_map2, cv::INTER_LINEAR);
  cv::resize(full, *left_out, r.out_size, 0, 0, cv::INTER_AREA);
  if (right_out && !right.empty()) {
    cv::remap(right, full, r.right_map1, r.right_map2, cv::INTER_LINEAR);
    cv::resize(full, *right_out, r.out_size, 0, 0, cv::INTER_AREA);
  }
}

Image ImageFromMat(const cv::Mat& m) {
  if (m.empty() || m.depth() != CV_8U || (m.channels() != 1 && m.channels() != 3))
    throw Error("map: expected an 8-bit grey or BGR image");
  const int c = m.channels();
  Image img(m.cols, m.rows, c);
  for (int y = 0; y < m.rows; ++y) {
    const unsigned char* row = m.ptr<unsigned char>(y);
    for (int x = 0; x < m.cols; ++x)
      for (int k = 0; k < c; ++k) img.at(c == 3 ? 2 - k : k, y, x) = row[x * c + k] / 255.0;  // BGR -> RGB
  }
  return img;
}

cv::Mat MatFromImage(const Image& img) {
  const int c = img.channels;
  cv::Mat m(img.height, img.width, c == 3 ? CV_8UC3 : CV_8UC1);
  for (int y = 0; y < img.height; ++y) {
    unsigned char* row = m.ptr<unsigned char>(y);
    for (int x = 0; x < img.width; ++x)
      for (int k = 0; k < c; ++k)
        row[x * c + k] = cv::saturate_cast<unsigned char>(std::lround(255.0 * img.at(c == 3 ? 2 - k : k, y, x)));
  }
  return m;
}

}  // namespace dkvins::map
