// The KLT speed / gyro options (gyro_prediction, temporal_back_check, stereo_back_check,
// stereo_seeded_levels): saved,
// loaded and compared like every other front-end option; defaults keep the earlier behaviour.
#include <gtest/gtest.h>

#include "frontend/frontend_options.h"

namespace dkvins::frontend {
namespace {

TEST(KltOptions, DefaultsKeepBackChecksAndNoGyroHint) {
  const FrontendOptions o;
  EXPECT_TRUE(o.temporal_back_check);
  EXPECT_TRUE(o.stereo_back_check);
  EXPECT_FALSE(o.gyro_prediction);
  EXPECT_EQ(o.stereo_seeded_levels, -1);
}

TEST(KltOptions, EachNewFieldRoundTripsAndCountsForEquality) {
  for (int field = 0; field < 4; ++field) {
    FrontendOptions a;
    if (field == 0) a.gyro_prediction = !a.gyro_prediction;
    if (field == 1) a.temporal_back_check = !a.temporal_back_check;
    if (field == 2) a.stereo_back_check = !a.stereo_back_check;
    if (field == 3) a.stereo_seeded_levels = 1;
    EXPECT_FALSE(a == FrontendOptions()) << field;
    YAML::Node n;
    a.Save(n);
    FrontendOptions b;
    b.Load(ConfigNode::LoadString(ToYamlString(n), "round_trip"));
    EXPECT_TRUE(a == b) << field;
  }
}

TEST(KltOptions, StereoSeededLevelsOutsideTheSearchedPyramidAreRejected) {
  FrontendOptions o;
  o.pyramid_levels = 3;
  for (const int ok : {-1, 0, 3}) {
    o.stereo_seeded_levels = ok;
    EXPECT_EQ(o.Check(), "") << ok;
  }
  for (const int bad : {-2, 4}) {
    o.stereo_seeded_levels = bad;
    EXPECT_NE(o.Check().find("stereo_seeded_levels"), std::string::npos) << bad;
  }
}

}  // namespace
}  // namespace dkvins::frontend
