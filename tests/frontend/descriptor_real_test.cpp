// ORB / SIFT / AKAZE trackers (MatchingTracker) on the real EuRoC V1_01 slice in
// ../shared/data/euroc_v101_micro: stereo matches verified independently against the
// calibrated epipolar geometry and triangulated depth; temporal tracks persist.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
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


struct StereoImage {
  Timestamp t;
  cv::Mat left, right;
};

std::vector<StereoImage> LoadFrames(const fs::path& mav0, size_t count) {
  std::ifstream csv(mav0 / "cam0" / "data.csv");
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
    if (!s.left.empty() && !s.right.empty()) out.push_back(s);
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct Bounds {
  size_t frames;               // first pairs of the slice (SIFT is slow: fewer)
  int min_stereo_per_pair;     // stereo matches in every pair
  double min_features;         // mean tracks per frame, as a fraction of max_features
  double min_median_length;    // median track length at the last frame
};

void CheckTracker(const std::string& name, const Bounds& bounds) {
  const fs::path mav0 = test::SharedDir() / kSlice / "mav0";
  const CameraCalibration cam0 = io::ReadCameraSensorYaml((mav0 / "cam0" / "sensor.yaml").string());
  const CameraCalibration cam1 = io::ReadCameraSensorYaml((mav0 / "cam1" / "sensor.yaml").string());
  const SE3 T_C1_C0 = cam1.T_B_C.Inverse() * cam0.T_B_C;
  const Mat3 E = EssentialMatrix(T_C1_C0);
  const double f1 = 0.5 * (cam1.camera.intrinsics().fx + cam1.camera.intrinsics().fy);
  const std::vector<StereoImage> frames = LoadFrames(mav0, bounds.frames);
  ASSERT_EQ(frames.size(), bounds.frames);

  // The front-end block of the shipped config.
  const ConfigNode cfg =
      ConfigNode::LoadFile((test::SourceDir() / ("configs/euroc/stereo_imu_" + name + ".yaml")).string());
  FrontendOptions options;
  options.Load(cfg.Child("frontend"));
  EXPECT_EQ(options.tracker, name);
  auto tracker = MakeTracker(options, cam0, &cam1);
  EXPECT_EQ(tracker->name(), name);
  int min_stereo = 1 << 30;
  double sum_features = 0, sum_stereo = 0, sum_continued = 0, worst_epipolar = 0;
  int rejected_epipolar = 0, rejected_ransac = 0;
  std::vector<double> depths, last_lengths;
  std::set<FeatureId> prev_ids;
  for (const StereoImage& s : frames) {
    const FeatureFrame f = tracker->Track(s.t, s.left, s.right);
    ASSERT_LE(static_cast<int>(f.features.size()), options.max_features);
    rejected_epipolar += f.num_rejected_epipolar;
    rejected_ransac += f.num_rejected_ransac;
    int stereo = 0, continued = 0;
    std::set<FeatureId> ids;
    last_lengths.clear();
    for (size_t i = 0; i < f.features.size(); ++i) {
      const TrackedFeature& a = f.features[i];
      EXPECT_TRUE(ids.insert(a.id).second) << name << ": duplicate id " << a.id;
      EXPECT_EQ(a.track_length > 1, prev_ids.count(a.id) == 1) << name << ": id " << a.id;
      continued += a.track_length > 1;
      last_lengths.push_back(a.track_length);
      for (size_t j = i + 1; j < f.features.size(); ++j)
        ASSERT_GE((a.uv0 - f.features[j].uv0).norm(), options.min_distance);
      if (!a.has_right) continue;
      ++stereo;
      const double d = EpipolarDistancePx(a.xy0, a.xy1, E, f1);
      worst_epipolar = std::max(worst_epipolar, d);
      EXPECT_LT(d, options.epipolar_threshold_px) << name;
      // Depth from the disparity after removing the inter-camera rotation: b f / (f (x0' - x1)).
      const Vec3 r = T_C1_C0.R() * Vec3(a.xy0.x(), a.xy0.y(), 1.0);
      const double disp = r.x() / r.z() - a.xy1.x();
      depths.push_back(disp > 0 ? T_C1_C0.t().norm() / disp : -1.0);
    }
    prev_ids = ids;
    min_stereo = std::min(min_stereo, stereo);
    sum_features += f.features.size();
    sum_stereo += stereo;
    sum_continued += continued;
  }
  const double n = static_cast<double>(frames.size());
  int behind = 0;
  for (double d : depths) behind += d <= 0.0;
  std::cout << "[ " << name << " ] features/frame " << sum_features / n << ", stereo/pair " << sum_stereo / n
            << " (min " << min_stereo << "), continued/frame " << sum_continued / (n - 1) << ", worst epipolar "
            << worst_epipolar << " px, median depth " << Median(depths) << " m, median track length at frame "
            << frames.size() << ": " << Median(last_lengths) << ", rejected by RANSAC " << rejected_ransac << ", by the epipolar check "
            << rejected_epipolar << "\n";
  EXPECT_GE(min_stereo, bounds.min_stereo_per_pair) << name;
  EXPECT_GE(sum_features / n, bounds.min_features * options.max_features) << name;
  // The room of V1_01: depths of about 1-10 m (the floor right below the MAV is closer).
  EXPECT_GT(Median(depths), 1.0) << name;
  EXPECT_LT(Median(depths), 8.0) << name;
  EXPECT_EQ(behind, 0) << name;
  EXPECT_GE(Median(last_lengths), bounds.min_median_length) << name;
}

// Bounds are ~60% of what was measured with the shipped configs (frames: stereo/pair min,
// features/frame, median track length at the last frame):
//   orb   12 pairs: min 38 (mean 47), 122 features, median length 5
//   sift   5 pairs: min 85 (mean 92 over 12), 150 features, median length 5
//   akaze  8 pairs: min 68 (mean 73 over 12), 106 features, median length 8
TEST(DescriptorReal, OrbStereoAndTracksOnV101Slice) {
  DKVINS_REQUIRE_SHARED(kSlice);
  CheckTracker("orb", {12, 23, 0.65, 3});
}
TEST(DescriptorReal, SiftStereoAndTracksOnV101Slice) {
  DKVINS_REQUIRE_SHARED(kSlice);
  CheckTracker("sift", {5, 50, 0.8, 3});
}
TEST(DescriptorReal, AkazeStereoAndTracksOnV101Slice) {
  DKVINS_REQUIRE_SHARED(kSlice);
  CheckTracker("akaze", {8, 40, 0.55, 5});
}

}  // namespace
}  // namespace dkvins::frontend
