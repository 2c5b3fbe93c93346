// LearnedOptions: defaults, round trip, validation, model file names per tracker and variant, and
// the factory's errors when a model is missing (DISK names scripts/fetch_models.sh).
#include "frontend/learned_options.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "frontend/frontend_options.h"
#include "frontend/tracker_factories.h"
#include "support/test_paths.h"

namespace dkvins::frontend {
namespace {

TEST(LearnedOptions, DefaultsValidAndRoundTrip) {
  LearnedOptions a;
  EXPECT_EQ(a.Check(), "");
  EXPECT_EQ(a.max_keypoints, 512);
  a.variant = "t16";
  a.threads = 2;
  a.matcher = "lightglue";
  a.depth_confidence = -1;
  a.width_confidence = 0.5;
  a.filter_threshold = 0.2;
  a.candidate_factor = 3;
  a.grid_cell_px = 32;
  a.subpixel_radius = 1;
  a.min_score_ratio = 0.5;
  a.stereo_matching = "lk";
  YAML::Node n;
  a.Save(n);
  LearnedOptions b;
  b.Load(ConfigNode::LoadString(ToYamlString(n), "rt"));
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(b == LearnedOptions());
}

TEST(LearnedOptions, InvalidValuesAreNamed) {
  LearnedOptions o;
  o.filter_threshold = 1.0;
  EXPECT_NE(o.Check().find("filter_threshold"), std::string::npos);
  o = LearnedOptions();
  o.threads = -1;
  EXPECT_NE(o.Check().find("threads"), std::string::npos);
  o = LearnedOptions();
  o.matcher = "superglue";
  EXPECT_NE(o.Check().find("matcher"), std::string::npos);
  o = LearnedOptions();
  o.subpixel_radius = 9;
  EXPECT_NE(o.Check().find("subpixel_radius"), std::string::npos);
  o = LearnedOptions();
  o.min_score_ratio = -0.1;
  EXPECT_NE(o.Check().find("min_score_ratio"), std::string::npos);
  o = LearnedOptions();
  o.stereo_matching = "flow";
  EXPECT_NE(o.Check().find("stereo_matching"), std::string::npos);
  EXPECT_THROW(LearnedOptions().Load(ConfigNode::LoadString("treads: 2\n", "c.yaml")), ConfigError);
}

TEST(LearnedOptions, ModelFilesPerTrackerAndVariant) {
  EXPECT_EQ(ExtractorModelFile("xfeat", ""), "xfeat.pt");
  EXPECT_EQ(ExtractorModelFile("aliked", ""), "aliked-n16.pt");
  EXPECT_EQ(ExtractorModelFile("aliked", "t16"), "aliked-t16.pt");
  EXPECT_EQ(ExtractorModelFile("disk", ""), "disk.pt");
  EXPECT_THROW(ExtractorModelFile("aliked", "x99"), ConfigError);
  EXPECT_THROW(ExtractorModelFile("xfeat", "n16"), ConfigError);
  EXPECT_THROW(ExtractorModelFile("klt", ""), ConfigError);
  EXPECT_EQ(LightGlueModelFile("xfeat"), "lighterglue-xfeat.pt");
  EXPECT_EQ(LightGlueModelFile("disk"), "lightglue-disk.pt");
  EXPECT_EQ(LightGlueModelFile("aliked"), "lightglue-aliked.pt");
}

TEST(LearnedOptions, MissingDiskWeightsNameFetchScript) {
  FrontendOptions o;
  o.tracker = "disk";
  o.learned.model_dir = (test::ScratchDir() / "no_models").string();
  try {
    MakeLearnedExtractor(o);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("scripts/fetch_models.sh"), std::string::npos) << msg;
    EXPECT_NE(msg.find("disk.pt"), std::string::npos) << msg;
    EXPECT_NE(msg.find(o.learned.model_dir), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace dkvins::frontend
