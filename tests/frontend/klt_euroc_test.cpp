// KltTracker on the real EuRoC V1_01 slice in ../shared/data/euroc_v101_micro.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/config.h"
#include "frontend/epipolar.h"
#include "frontend/tracker.h"
#include "io/sensor_yaml.h"
#include "support/test_paths.h"

namespace dkvins::frontend {
namespace {

namespace fs = std::filesystem;
const char* kSlice = "data/euroc_v101_micro";
constexpr double kFloorRow = 320.0;  // cam0 rows below this see the floor close to the MAV


struct StereoImage {
  Timestamp t;
  cv::Mat left, right;
};

std::vector<StereoImage> LoadFrames(const fs::path& mav0, size_t count) {
  std::ifstream csv(mav0 / "cam0" / "data.csv");
  EXPECT_TRUE(csv.good());
  std::vector<StereoImage> out;
  std::string line;
  while (out.size() < count && std::getline(csv, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos) continue;
    std::string name = line.substr(comma + 1);
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
    StereoImage s;
    s.t = std::stoll(line.substr(0, comma));
    s.left = cv::imread((mav0 / "cam0" / "data" / name).string(), cv::IMREAD_GRAYSCALE);
    s.right = cv::imread((mav0 / "cam1" / "data" / name).string(), cv::IMREAD_GRAYSCALE);
    if (s.left.empty() || s.right.empty()) continue;
    out.push_back(s);
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(KltEuroc, StereoTrackingOnV101Slice) {
  DKVINS_REQUIRE_SHARED(kSlice);
  const fs::path mav0 = test::SharedDir() / kSlice / "mav0";
  const CameraCalibration cam0 = io::ReadCameraSensorYaml((mav0 / "cam0" / "sensor.yaml").string());
  const CameraCalibration cam1 = io::ReadCameraSensorYaml((mav0 / "cam1" / "sensor.yaml").string());
  // The calibration the brief states for EuRoC.
  EXPECT_DOUBLE_EQ(cam0.camera.intrinsics().fx, 458.654);
  EXPECT_DOUBLE_EQ(cam0.camera.intrinsics().coeffs[0], -0.28340811);
  EXPECT_DOUBLE_EQ(cam1.camera.intrinsics().cx, 379.999);
  EXPECT_DOUBLE_EQ(cam1.camera.intrinsics().coeffs[3], -3.55590700e-05);
  const SE3 T_C1_C0 = cam1.T_B_C.Inverse() * cam0.T_B_C;
  EXPECT_NEAR(T_C1_C0.t().norm(), 0.110, 0.002);  // EuRoC stereo baseline

  const std::vector<StereoImage> frames = LoadFrames(mav0, 40);
  ASSERT_EQ(frames.size(), 40u);

  const FrontendOptions options;
  auto tracker = MakeTracker(options, cam0, &cam1);
  const Mat3 E = EssentialMatrix(T_C1_C0);
  const double f1 = 0.5 * (cam1.camera.intrinsics().fx + cam1.camera.intrinsics().fy);

  double sum_features = 0, sum_stereo = 0, sum_upper = 0, sum_upper_stereo = 0;
  std::vector<double> ms, disparity_px, median_length;
  int rejected_ransac = 0, rejected_epipolar = 0;
  double worst_epipolar = 0.0;
  double cpu_ms = 0.0;  // process CPU time (all OpenCV threads), less sensitive to machine load
  for (const StereoImage& s : frames) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    const FeatureFrame f = tracker->Track(s.t, s.left, s.right);
    cpu_ms += 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    EXPECT_EQ(f.t, s.t);
    EXPECT_LE(static_cast<int>(f.features.size()), options.max_features);
    rejected_ransac += f.num_rejected_ransac;
    rejected_epipolar += f.num_rejected_epipolar;
    sum_features += f.features.size();
    std::set<FeatureId> ids;
    std::vector<double> lengths;
    for (size_t i = 0; i < f.features.size(); ++i) {
      const TrackedFeature& a = f.features[i];
      EXPECT_TRUE(ids.insert(a.id).second) << "duplicate id " << a.id;
      EXPECT_TRUE(cam0.camera.InImage(a.uv0));
      lengths.push_back(a.track_length);
      // xy0 is the undistortion of uv0.
      Vec2 uv;
      ASSERT_TRUE(cam0.camera.DistortFromNormalized(a.xy0, &uv));
      EXPECT_LT((uv - a.uv0).norm(), 1e-3);
      for (size_t j = i + 1; j < f.features.size(); ++j)
        ASSERT_GE((a.uv0 - f.features[j].uv0).norm(), options.min_distance);
      const bool upper = a.uv0.y() < kFloorRow;
      sum_upper += upper;
      if (!a.has_right) continue;
      ++sum_stereo;
      sum_upper_stereo += upper;
      EXPECT_TRUE(cam1.camera.InImage(a.uv1));
      const double d = EpipolarDistancePx(a.xy0, a.xy1, E, f1);
      worst_epipolar = std::max(worst_epipolar, d);
      EXPECT_LE(d, options.epipolar_threshold_px);
      // Disparity after removing the inter-camera rotation: f (x0' - x1), x0' = R_10 x0.
      const Vec3 r = T_C1_C0.R() * Vec3(a.xy0.x(), a.xy0.y(), 1.0);
      disparity_px.push_back(f1 * (r.x() / r.z() - a.xy1.x()));
    }
    median_length.push_back(Median(lengths));
  }
  const double n = static_cast<double>(frames.size());
  const double mean_disp = std::accumulate(disparity_px.begin(), disparity_px.end(), 0.0) / disparity_px.size();
  const double depth_m = T_C1_C0.t().norm() * f1 / Median(disparity_px);
  int negative = 0;
  for (double d : disparity_px) negative += d < 0.0;
  std::cout << "[ KLT ] features/frame " << sum_features / n << ", stereo " << sum_stereo / sum_features
            << " (rows < " << kFloorRow << ": " << sum_upper_stereo / sum_upper << ")"
            << ", median track length first/last " << median_length[1] << "/" << median_length.back()
            << ", RANSAC rejected " << rejected_ransac << ", epipolar rejected " << rejected_epipolar
            << ", worst epipolar " << worst_epipolar << " px, mean disparity " << mean_disp
            << " px (median depth " << depth_m << " m), median " << Median(ms) << " ms/stereo frame (wall), " << cpu_ms / n << " ms CPU\n";
  RecordProperty("median_ms_per_stereo_frame", std::to_string(Median(ms)));

  EXPECT_GE(sum_features / n, 100.0);
  // Stereo matches: the MAV sits on the floor in this slice. The bottom third of cam0 sees the
  // floor at ~0.2-0.6 m: disparities of 80-250 px with a strong vertical shear of the disparity
  // across an LK window, and partly hidden from cam1 by the mat in front of it. Translational
  // LK matches ~84 % above that region and few below (measured 48 % overall).
  EXPECT_GE(sum_upper_stereo / sum_upper, 0.75);
  EXPECT_GE(sum_stereo / sum_features, 0.4);
  // Nearly static MAV: tracks persist, the median track length keeps growing.
  EXPECT_GT(median_length[20], median_length[5]);
  EXPECT_GT(median_length.back(), median_length[20]);
  EXPECT_GE(median_length.back(), 20.0);
  // A room seen with a 0.11 m baseline and f ~ 457 px: depths of ~1-10 m give 5-50 px.
  EXPECT_GT(mean_disp, 5.0);
  EXPECT_LT(mean_disp, 60.0);
  EXPECT_GT(depth_m, 1.0);
  EXPECT_LT(depth_m, 10.0);
  EXPECT_LT(negative, 0.02 * disparity_px.size() + 1);
}

TEST(KltEuroc, MonoTrackingOnV101Slice) {
  DKVINS_REQUIRE_SHARED(kSlice);
  const fs::path mav0 = test::SharedDir() / kSlice / "mav0";
  const CameraCalibration cam0 = io::ReadCameraSensorYaml((mav0 / "cam0" / "sensor.yaml").string());
  const std::vector<StereoImage> frames = LoadFrames(mav0, 15);
  ASSERT_EQ(frames.size(), 15u);
  auto tracker = MakeTracker(FrontendOptions(), cam0, nullptr);
  size_t total = 0;
  for (const StereoImage& s : frames) {
    const FeatureFrame f = tracker->Track(s.t, s.left, cv::Mat());
    total += f.features.size();
    for (const auto& a : f.features) EXPECT_FALSE(a.has_right);
    EXPECT_EQ(f.num_rejected_epipolar, 0);
  }
  EXPECT_GE(total, 100u * frames.size());
}

}  // namespace
}  // namespace dkvins::frontend
