// Parity of the C++ (LibTorch) runtime with the Python models: tools/models/reference_outputs.py
// ran the exported TorchScript on the first left (and right) image of the real micro slice
// (the `models` target writes <build>/models/<net>_ref.bin); C++ must reproduce it to 1e-4.
#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "learned/keypoint_model.h"
#include "learned/lightglue_model.h"
#include "learned/test_models.h"

namespace dkvins::learned {
namespace {

cv::Mat FirstImage(const char* cam) {
  const auto dir = test::SharedDir() / "data/euroc_v101_micro/mav0" / cam / "data";
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return cv::imread(files.front().string(), cv::IMREAD_GRAYSCALE);
}

double MaxAbsDiff(const float* a, const std::vector<float>& b) {
  double w = 0;
  for (size_t i = 0; i < b.size(); ++i) w = std::max(w, double(std::abs(a[i] - b[i])));
  return w;
}

void CheckExtractor(const std::string& net) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(model_path, net + ".pt");
  DKVINS_REQUIRE_BUILT_MODEL(ref_path, net + "_ref.bin");
  const auto ref = test::ReadReference(ref_path);
  ASSERT_EQ(ref.size(), 6u);
  const cv::Mat img = FirstImage("cam0");
  ASSERT_FALSE(img.empty());
  // Same input as Python, bit for bit.
  const HostTensor x = GrayToTensor(img);
  ASSERT_EQ(ref[1].shape, x.shape);
  EXPECT_EQ(MaxAbsDiff(x.f32.data(), ref[1].data), 0.0);
  KeypointModel m(model_path.string(), {});
  const auto out = m.Detect(img, static_cast<int>(ref[0].data[0]), ref[0].data[1]);
  ASSERT_EQ(ref[2].shape, (std::vector<int64_t>{out.size(), 2}));
  ASSERT_GT(out.size(), 100);
  std::vector<float> kp(2 * out.size());
  for (int i = 0; i < out.size(); ++i) {
    kp[2 * i] = out.keypoints[i].x;
    kp[2 * i + 1] = out.keypoints[i].y;
  }
  EXPECT_LT(MaxAbsDiff(kp.data(), ref[2].data), 1e-4);
  EXPECT_LT(MaxAbsDiff(out.scores.data(), ref[3].data), 1e-4);
  ASSERT_EQ(ref[4].shape[1], out.descriptors.cols);
  EXPECT_LT(MaxAbsDiff(out.descriptors.ptr<float>(), ref[4].data), 1e-4);
  EXPECT_LT(MaxAbsDiff(out.score_map.ptr<float>(), ref[5].data), 1e-4);
}

TEST(RealParity, XFeat) { CheckExtractor("xfeat"); }
TEST(RealParity, AlikedN16) { CheckExtractor("aliked-n16"); }

TEST(RealParity, LighterGlueXFeat) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(model_path, "lighterglue-xfeat.pt");
  DKVINS_REQUIRE_BUILT_MODEL(ref_path, "lighterglue-xfeat_ref.bin");
  const auto ref = test::ReadReference(ref_path);
  ASSERT_EQ(ref.size(), 9u);
  auto points = [](const test::RefTensor& t) {
    std::vector<cv::Point2f> p(t.shape[0]);
    for (size_t i = 0; i < p.size(); ++i) p[i] = {t.data[2 * i], t.data[2 * i + 1]};
    return p;
  };
  auto rows = [](const test::RefTensor& t) {
    cv::Mat m(static_cast<int>(t.shape[0]), static_cast<int>(t.shape[1]), CV_32F);
    std::copy(t.data.begin(), t.data.end(), m.ptr<float>());
    return m;
  };
  LightGlueParams p;
  p.depth_confidence = ref[0].data[0];
  p.width_confidence = ref[0].data[1];
  p.filter_threshold = ref[0].data[2];
  LightGlueModel m(model_path.string(), {});
  const auto out = m.Match(points(ref[1]), points(ref[2]), rows(ref[3]), rows(ref[4]),
                           {static_cast<int>(ref[5].data[0]), static_cast<int>(ref[5].data[1])}, p);
  ASSERT_EQ(static_cast<int64_t>(out.matches.size()), ref[6].shape[0]);
  ASSERT_GT(out.matches.size(), 100u);
  for (size_t k = 0; k < out.matches.size(); ++k) {
    EXPECT_EQ(out.matches[k][0], static_cast<int>(ref[6].data[2 * k]));
    EXPECT_EQ(out.matches[k][1], static_cast<int>(ref[6].data[2 * k + 1]));
  }
  EXPECT_LT(MaxAbsDiff(out.scores.data(), ref[7].data), 1e-4);
  EXPECT_EQ(out.layers_used, static_cast<int>(ref[8].data[0]));
}

}  // namespace
}  // namespace dkvins::learned
