#include "frontend/frontend_options.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins::frontend {
namespace {

TEST(FrontendOptions, DefaultsAreVinsLikeAndValid) {
  const FrontendOptions o;
  EXPECT_EQ(o.Check(), "");
  EXPECT_EQ(o.max_features, 150);
  EXPECT_EQ(o.min_distance, 30.0);
  EXPECT_EQ(o.ransac_threshold_px, 1.0);
  EXPECT_EQ(o.klt_window, 21);
  EXPECT_EQ(o.pyramid_levels, 3);
  EXPECT_EQ(o.fb_threshold_px, 0.5);
  EXPECT_EQ(o.epipolar_threshold_px, 1.0);
  EXPECT_TRUE(o.use_ransac);
  EXPECT_TRUE(o.stereo);
  EXPECT_TRUE(o.equalize);
}

TEST(FrontendOptions, RoundTrip) {
  FrontendOptions a;
  a.max_features = 200;
  a.min_distance = 0.1 + 0.2;
  a.use_ransac = false;
  a.stereo = false;
  a.equalize = false;
  a.klt_window = 15;
  a.pyramid_levels = 4;
  a.fb_threshold_px = 1.0 / 3.0;
  a.epipolar_threshold_px = 2.5;
  a.ransac_focal_px = 500.0;
  a.max_ray_angle_deg = 70.0;
  YAML::Node n;
  a.Save(n);
  FrontendOptions b;
  b.Load(ConfigNode::LoadString(ToYamlString(n), "round_trip"));
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(b == FrontendOptions());
}

TEST(FrontendOptions, LoadsNestedAndKeepsDefaults) {
  auto root = ConfigNode::LoadString("frontend:\n  max_features: 80\n  stereo: false\n", "cfg.yaml");
  FrontendOptions o;
  o.Load(root.Child("frontend"));
  EXPECT_EQ(o.max_features, 80);
  EXPECT_FALSE(o.stereo);
  EXPECT_EQ(o.min_distance, 30.0);
}

TEST(FrontendOptions, UnknownKeyIsAnErrorNamingFileAndKey) {
  auto root = ConfigNode::LoadString("frontend:\n  max_feature: 80\n", "cfg/euroc.yaml");
  FrontendOptions o;
  try {
    o.Load(root.Child("frontend"));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cfg/euroc.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("frontend.max_feature"), std::string::npos) << msg;
  }
}

TEST(FrontendOptions, InvalidValuesAreRejected) {
  FrontendOptions o;
  o.klt_window = 20;
  EXPECT_NE(o.Check().find("klt_window"), std::string::npos);
  o = FrontendOptions();
  o.max_features = 0;
  EXPECT_NE(o.Check().find("max_features"), std::string::npos);
  o = FrontendOptions();
  o.tracker = "sift9000";
  EXPECT_NE(o.Check().find("sift9000"), std::string::npos);
  o = FrontendOptions();
  o.epipolar_threshold_px = -1;
  EXPECT_NE(o.Check(), "");
  o = FrontendOptions();
  o.max_ray_angle_deg = 95.0;  // the estimator takes no ray at or past 90 deg
  EXPECT_NE(o.Check().find("max_ray_angle_deg must be in (0, 90]"), std::string::npos) << o.Check();

  auto n = ConfigNode::LoadString("fb_threshold_px: -0.5\n", "bad.yaml");
  try {
    FrontendOptions p;
    p.Load(n);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("fb_threshold_px"), std::string::npos) << msg;
  }
  EXPECT_THROW(FrontendOptions().Load(ConfigNode::LoadString("stereo: maybe\n", "t.yaml")), ConfigError);
}

TEST(FrontendOptions, MatchingAndPreprocessingOptionsRoundTrip) {
  FrontendOptions a;
  a.tracker = "sift";
  a.equalization = "global";
  a.blur_sigma = 1.25;
  a.match_candidates = 900;
  a.match_radius_px = 33.5;
  a.stereo_band_px = 1.5;
  a.skip_ransac_for_learned_matcher = true;
  a.refine_lk = true;
  a.refine_window = 15;
  a.refine_max_px = 3.5;
  a.descriptor.orb_features = 1000;
  a.descriptor.orb_detect_factor = 2;
  a.descriptor.sift_features = 700;
  a.descriptor.sift_octave_layers = 4;
  a.descriptor.sift_contrast_threshold = 0.03;
  a.descriptor.sift_edge_threshold = 12.0;
  a.descriptor.sift_sigma = 1.5;
  a.descriptor.akaze_threshold = 0.002;
  a.descriptor.akaze_octaves = 3;
  a.descriptor.akaze_octave_layers = 2;
  a.descriptor.bucket_px = 40;
  a.descriptor.min_separation_px = 2.5;
  a.descriptor.ratio = 0.8;
  a.descriptor.cross_check = true;
  YAML::Node n;
  a.Save(n);
  FrontendOptions b;
  b.Load(ConfigNode::LoadString(ToYamlString(n), "round_trip"));
  EXPECT_TRUE(a == b);
  // Every new field takes part in ==.
  auto differs = [&](auto change) {
    FrontendOptions c = a;
    change(c);
    return !(c == a);
  };
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.equalization = "none"; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.blur_sigma = 0.0; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.match_candidates = 1; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.match_radius_px = 0.0; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.stereo_band_px = 1.0; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.skip_ransac_for_learned_matcher = false; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.refine_lk = false; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.refine_window = 11; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.refine_max_px = 4.0; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.descriptor.orb_detect_factor = 4; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.descriptor.sift_sigma = 1.6; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.descriptor.akaze_octave_layers = 4; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.descriptor.min_separation_px = 3.0; }));
  EXPECT_TRUE(differs([](FrontendOptions& c) { c.descriptor.bucket_px = 0; }));
}

TEST(FrontendOptions, EqualizationKeysAreBackwardCompatible) {
  FrontendOptions o;
  EXPECT_EQ(o.EffectiveEqualization(), "clahe");
  EXPECT_EQ(o.blur_sigma, 0.0);
  // The older boolean alone still turns equalisation off.
  o.Load(ConfigNode::LoadString("equalize: false\n", "old.yaml"));
  EXPECT_EQ(o.EffectiveEqualization(), "none");
  FrontendOptions g;
  g.Load(ConfigNode::LoadString("equalization: global\n", "new.yaml"));
  EXPECT_EQ(g.EffectiveEqualization(), "global");
  try {
    FrontendOptions bad;
    bad.Load(ConfigNode::LoadString("equalization: sometimes\n", "bad.yaml"));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("equalization"), std::string::npos) << e.what();
  }
  o = FrontendOptions();
  o.blur_sigma = -1;
  EXPECT_NE(o.Check().find("blur_sigma"), std::string::npos);
  o = FrontendOptions();
  o.refine_window = 12;  // even
  EXPECT_NE(o.Check().find("refine_window"), std::string::npos);
  o = FrontendOptions();
  o.refine_max_px = std::nan("");
  EXPECT_NE(o.Check().find("refine_max_px"), std::string::npos);
  o = FrontendOptions();
  o.descriptor.min_separation_px = -1;
  EXPECT_NE(o.Check().find("min_separation_px"), std::string::npos);
  o = FrontendOptions();
  o.descriptor.orb_detect_factor = 0;
  EXPECT_NE(o.Check().find("orb_detect_factor"), std::string::npos);
}

}  // namespace
}  // namespace dkvins::frontend
