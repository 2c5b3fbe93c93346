// loop: options of the fundamental-matrix gate and the describer: parsed, saved and checked with
// clear errors.
#include <gtest/gtest.h>

#include "core/error.h"
#include "loop/loop_options.h"

namespace dkvins::loop {
namespace {

LoopOptions Parse(const std::string& yaml) {
  LoopOptions o;
  o.Load(ConfigNode::LoadString(yaml, "cfg/run.yaml").Child("loop"));
  return o;
}

TEST(LoopOptions, FundamentalGateKeysRoundTrip) {
  EXPECT_EQ(LoopOptions{}.detector.fundamental, FundamentalCheck::kAuto);
  const LoopOptions o = Parse("loop:\n  fundamental: always\n  fundamental_px: 1.5\n");
  EXPECT_EQ(o.detector.fundamental, FundamentalCheck::kAlways);
  EXPECT_EQ(o.detector.fundamental_px, 1.5);
  EXPECT_EQ(Parse("loop:\n  fundamental: never\n").detector.fundamental, FundamentalCheck::kNever);
  YAML::Node n;
  o.Save(n);
  YAML::Node root;
  root["loop"] = n;
  const LoopOptions b = Parse(YAML::Dump(root));
  EXPECT_EQ(b.detector.fundamental, FundamentalCheck::kAlways);
  EXPECT_EQ(b.detector.fundamental_px, 1.5);
}

TEST(LoopOptions, ReuseFrontendFeaturesRoundTrips) {
  EXPECT_TRUE(LoopOptions{}.describer.reuse_frontend_features);
  const LoopOptions o = Parse("loop:\n  reuse_frontend_features: false\n");
  EXPECT_FALSE(o.describer.reuse_frontend_features);
  YAML::Node n;
  o.Save(n);
  YAML::Node root;
  root["loop"] = n;
  EXPECT_FALSE(Parse(YAML::Dump(root)).describer.reuse_frontend_features);
  EXPECT_THROW(Parse("loop:\n  reuse_frontend_features: maybe\n"), ConfigError);
}

TEST(LoopOptions, BadFundamentalValuesNameFileAndKey) {
  try {
    Parse("loop:\n  fundamental: sometimes\n");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("cfg/run.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("loop.fundamental"), std::string::npos) << m;
    EXPECT_NE(m.find("sometimes"), std::string::npos) << m;
  }
  const LoopOptions o = Parse("loop:\n  fundamental_px: 0\n");
  EXPECT_NE(o.Check().find("loop.fundamental_px"), std::string::npos) << o.Check();
}

}  // namespace
}  // namespace dkvins::loop
