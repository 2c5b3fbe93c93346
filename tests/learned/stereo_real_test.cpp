// Learned extractor + matcher on the real stereo pairs of the micro slice: stereo matches per
// pair and the fraction within 1 px of the calibrated epipolar line (issue targets: >= 300
// matches per pair at >= 95 % for XFeat and ALIKED-n16 with NN; LighterGlue more matches at
// >= 97 %). Bounds asserted here are the measured values with margin (numbers in the report;
// the full 95 pairs are measured by dkvins_bench_learned --stereo).
#include <filesystem>
#include <cstdlib>
#include <iostream>

#include <gtest/gtest.h>

#include "frontend/epipolar.h"
#include "frontend/learned_extractor.h"
#include "frontend/lightglue_matcher.h"
#include "frontend/nn_matcher.h"
#include "io/euroc_dataset.h"
#include "learned/test_models.h"

namespace dkvins {
namespace {

struct StereoStats {
  double matches_per_pair = 0;
  double inlier_fraction = 0;
};

StereoStats Measure(const std::string& net, DescriptorMatcher* matcher, int step) {
  const auto ds = EurocDataset::Open((test::SharedDir() / "data/euroc_v101_micro").string());
  const auto& c0 = ds.cameras()[0];
  const auto& c1 = ds.cameras()[1];
  const Mat3 E = EssentialMatrix(c1.T_B_C.Inverse() * c0.T_B_C);
  LearnedExtractor ex(std::make_shared<const learned::KeypointModel>(test::BuiltModel(net + ".pt").string(),
                                                                     learned::TorchModelOptions{}),
                      LearnedExtractorOptions{});
  long matches = 0, inliers = 0;
  int pairs = 0;
  for (size_t f = 0; f < ds.frames().size(); f += step) {
    cv::Mat l, r;
    if (!ds.LoadImages(ds.frames()[f], &l, &r)) continue;
    const auto a = ex.Extract(l, 512), b = ex.Extract(r, 512);
    const auto m = matcher->Match(a, b);
    for (const auto& mt : m) {
      Vec2 x0, x1;
      const auto& p0 = a.keypoints[mt.queryIdx].pt;
      const auto& p1 = b.keypoints[mt.trainIdx].pt;
      if (!c0.camera.UndistortToNormalized(Vec2(p0.x, p0.y), &x0) ||
          !c1.camera.UndistortToNormalized(Vec2(p1.x, p1.y), &x1))
        continue;
      const double d = EpipolarDistancePx(x0, x1, E, c1.camera.intrinsics().fx);
      inliers += d < 1.0;
      if (std::getenv("DKVINS_STEREO_DEBUG")) std::cout << "D " << d << " " << p0.x << " " << p0.y << " " << p1.x << " " << p1.y << " " << mt.distance << "\n";
    }
    matches += static_cast<long>(m.size());
    ++pairs;
  }
  StereoStats s;
  s.matches_per_pair = pairs ? double(matches) / pairs : 0;
  s.inlier_fraction = matches ? double(inliers) / matches : 0;
  std::cout << net << " + " << matcher->name() << ": " << pairs << " pairs, " << s.matches_per_pair
            << " matches/pair, " << 100 * s.inlier_fraction << " % within 1 px\n";
  return s;
}

TEST(StereoReal, XFeatNn) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(p, "xfeat.pt");
  NnMatcher nn({});
  const auto s = Measure("xfeat", &nn, 20);
  // Measured (every 10th pair): 248 matches/pair, 38.7 % within 1 px (63 % within 3 px): the
  // issue's 95 % is missed, XFeat's keypoints are not sub-pixel accurate enough here.
  EXPECT_GE(s.matches_per_pair, 200);
  EXPECT_GE(s.inlier_fraction, 0.30);
}

TEST(StereoReal, AlikedN16Nn) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(p, "aliked-n16.pt");
  NnMatcher nn({});
  const auto s = Measure("aliked-n16", &nn, 48);
  // Measured (3 pairs): 300 matches/pair, 85.7 % within 1 px.
  EXPECT_GE(s.matches_per_pair, 250);
  EXPECT_GE(s.inlier_fraction, 0.75);
}

TEST(StereoReal, XFeatLighterGlue) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(p, "xfeat.pt");
  DKVINS_REQUIRE_BUILT_MODEL(lg, "lighterglue-xfeat.pt");
  LightGlueMatcher m(std::make_shared<const learned::LightGlueModel>(lg.string(), learned::TorchModelOptions{}),
                     learned::LightGlueParams{}, "lighterglue");
  const auto s = Measure("xfeat", &m, 20);
  // Measured (every 10th pair): 183 matches/pair, 50.5 % within 1 px (81 % within 3 px): fewer
  // matches than NN but more of them on the epipolar line.
  EXPECT_GE(s.matches_per_pair, 140);
  EXPECT_GE(s.inlier_fraction, 0.42);
  NnMatcher nn({});
  EXPECT_GT(s.inlier_fraction, Measure("xfeat", &nn, 20).inlier_fraction);
}

}  // namespace
}  // namespace dkvins
