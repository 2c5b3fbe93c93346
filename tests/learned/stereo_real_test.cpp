// Learned extractor (MakeLearnedExtractor) + matcher on the real stereo pairs of the micro
// slice: raw mutual matches per pair (before the tracker's epipolar gate) and the fraction within 1 px (and 3 px) of the calibrated epipolar line.
// Issue targets: >= 300 matches per pair at >= 95 % for XFeat and ALIKED-n16 with NN;
// LighterGlue more matches than NN at >= 97 %. The bounds are regression guards just below the
// measured values (raise them when the front-end improves, never lower them).
// DKVINS_STEREO_DEBUG=1 prints every match (D frame dist x0 y0 x1 y1 descriptor-distance);
// DKVINS_STEREO_SUBPIXEL=R overrides learned.subpixel_radius (0 = XFeat without refinement).
#include <filesystem>
#include <cstdlib>
#include <iostream>

#include <gtest/gtest.h>

#include "frontend/epipolar.h"
#include "frontend/frontend_options.h"
#include "frontend/learned_extractor.h"
#include "frontend/lightglue_matcher.h"
#include "frontend/nn_matcher.h"
#include "frontend/tracker_factories.h"
#include "io/euroc_dataset.h"
#include "learned/test_models.h"

namespace dkvins::learned {
namespace {

struct StereoStats {
  double matches_per_pair = 0;
  double inlier_fraction = 0;     // within 1 px of the epipolar line
  double within3_fraction = 0;    // within 3 px
};

// The front-end options of `tracker` with the models of this build, set for unconstrained
// matching: NN with cosine >= 0.82 (the XFeat authors' bound; the tracker itself matches stereo
// inside the epipolar band and keeps the looser default) and the grid's score floor at 0.9.
frontend::FrontendOptions Options(const std::string& tracker, const std::string& variant = "") {
  frontend::FrontendOptions o;
  o.tracker = tracker;
  o.learned.variant = variant;
  o.learned.model_dir = (test::BinaryDir() / "models").string();
  o.learned.nn_max_distance = 0.6;
  o.learned.min_score_ratio = 0.9;
  if (const char* r = std::getenv("DKVINS_STEREO_SUBPIXEL")) o.learned.subpixel_radius = std::atoi(r);
  return o;
}

frontend::NnMatcherOptions NnOptions(const frontend::LearnedOptions& l) {
  frontend::NnMatcherOptions nn;
  nn.max_distance = l.nn_max_distance;
  nn.ratio = l.nn_ratio;
  return nn;
}

// Raw mutual matches (before the tracker's epipolar gate) of every step-th stereo pair.
StereoStats Measure(const frontend::FrontendOptions& o, frontend::DescriptorMatcher* matcher, int step) {
  const auto ds = io::EurocDataset::Open((test::SharedDir() / "data/euroc_v101_micro").string());
  const auto& c0 = ds.cameras()[0];
  const auto& c1 = ds.cameras()[1];
  const Mat3 E = frontend::EssentialMatrix(c1.T_B_C.Inverse() * c0.T_B_C);
  auto ex = frontend::MakeLearnedExtractor(o);
  const int budget = o.learned.max_keypoints;
  long matches = 0, inliers = 0, within3 = 0;
  int pairs = 0;
  const bool debug = std::getenv("DKVINS_STEREO_DEBUG") != nullptr;
  for (size_t f = 0; f < ds.frames().size(); f += step) {
    cv::Mat l, r;
    if (!ds.LoadImages(ds.frames()[f], &l, &r)) continue;
    const auto a = ex->Extract(l, budget), b = ex->Extract(r, budget);
    const auto m = matcher->Match(a, b);
    for (const auto& mt : m) {
      Vec2 x0, x1;
      const auto& p0 = a.keypoints[mt.queryIdx].pt;
      const auto& p1 = b.keypoints[mt.trainIdx].pt;
      if (!c0.camera.UndistortToNormalized(Vec2(p0.x, p0.y), &x0) ||
          !c1.camera.UndistortToNormalized(Vec2(p1.x, p1.y), &x1))
        continue;
      const double d = frontend::EpipolarDistancePx(x0, x1, E, c1.camera.intrinsics().fx);
      inliers += d < 1.0;
      within3 += d < 3.0;
      if (debug) std::cout << "D " << f << " " << d << " " << p0.x << " " << p0.y << " " << p1.x << " " << p1.y << " " << mt.distance << "\n";
    }
    matches += static_cast<long>(m.size());
    ++pairs;
  }
  StereoStats s;
  s.matches_per_pair = pairs ? double(matches) / pairs : 0;
  s.inlier_fraction = matches ? double(inliers) / matches : 0;
  s.within3_fraction = matches ? double(within3) / matches : 0;
  std::cout << ex->name() << " + " << matcher->name() << ": " << pairs << " pairs, " << s.matches_per_pair
            << " matches/pair, " << 100 * s.inlier_fraction << " % within 1 px, " << 100 * s.within3_fraction
            << " % within 3 px\n";
  return s;
}

TEST(StereoReal, XFeatNn) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(p, "xfeat.pt");
  const auto o = Options("xfeat");
  frontend::NnMatcher nn(NnOptions(o.learned));
  const auto s = Measure(o, &nn, 20);
  // Measured (every 20th pair): 238 matches/pair, 56.1 % within 1 px, 79.1 % within 3 px (was
  // 250 at 39 % / 64 % with cosine >= 0.5, no score floor and no sub-pixel refinement). The 95 % target is missed: XFeat's keypoints are not repeatable to
  // a pixel (one 65-way classification per 8x8 cell, see the report). Without the sub-pixel
  // refinement (DKVINS_STEREO_SUBPIXEL=0): 51.1 % within 1 px.
  EXPECT_GE(s.matches_per_pair, 225);
  EXPECT_GE(s.inlier_fraction, 0.53);
  EXPECT_GE(s.within3_fraction, 0.76);
}

TEST(StereoReal, AlikedN16Nn) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(p, "aliked-n16.pt");
  const auto o = Options("aliked", "n16");
  frontend::NnMatcher nn(NnOptions(o.learned));
  const auto s = Measure(o, &nn, 48);
  // Measured (2 pairs): 328 matches/pair, 95.9 % within 1 px, 99.4 % within 3 px.
  EXPECT_GE(s.matches_per_pair, 310);
  EXPECT_GE(s.inlier_fraction, 0.94);
  EXPECT_GE(s.within3_fraction, 0.98);
}

TEST(StereoReal, AlikedT16Nn) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(p, "aliked-t16.pt");
  const auto o = Options("aliked", "t16");
  frontend::NnMatcher nn(NnOptions(o.learned));
  const auto s = Measure(o, &nn, 48);
  // Measured (2 pairs): 326 matches/pair, 94.8 % within 1 px, 98.5 % within 3 px.
  EXPECT_GE(s.matches_per_pair, 310);
  EXPECT_GE(s.inlier_fraction, 0.93);
  EXPECT_GE(s.within3_fraction, 0.97);
}

TEST(StereoReal, XFeatLighterGlue) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  DKVINS_REQUIRE_BUILT_MODEL(p, "xfeat.pt");
  DKVINS_REQUIRE_BUILT_MODEL(lg, "lighterglue-xfeat.pt");
  const auto o = Options("xfeat");
  learned::LightGlueParams params;  // as MakeLearnedTracker sets them
  params.depth_confidence = o.learned.depth_confidence;
  params.width_confidence = o.learned.width_confidence;
  params.filter_threshold = o.learned.filter_threshold;
  frontend::LightGlueMatcher m(std::make_shared<const learned::LightGlueModel>(lg.string(), learned::TorchModelOptions{}),
                     params, "lighterglue");
  const auto s = Measure(o, &m, 20);
  // Measured (every 20th pair): 219 matches/pair, 61.9 % within 1 px, 88.0 % within 3 px: fewer
  // matches than NN but more of them on the epipolar line (issue 5's >= 97 % is missed).
  EXPECT_GE(s.matches_per_pair, 205);
  EXPECT_GE(s.inlier_fraction, 0.59);
  EXPECT_GE(s.within3_fraction, 0.85);
  frontend::NnMatcher nn(NnOptions(o.learned));
  EXPECT_GT(s.inlier_fraction, Measure(o, &nn, 20).inlier_fraction);
}

}  // namespace
}  // namespace dkvins::learned
