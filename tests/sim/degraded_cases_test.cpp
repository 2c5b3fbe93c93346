// The simulator's degraded cases of issue 16: the low-texture room, exposure jumps, the
// low-light gain.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "sim/euroc_writer.h"
#include "sim/scene.h"
#include "sim/sim_options.h"

namespace dkvins::sim {
namespace {

// Mean absolute difference of neighbouring texels: the texture's contrast at the finest scale
// (what corners and descriptors feed on).
double MeanGradient(const Texture& t) {
  double sum = 0.0;
  long n = 0;
  for (int y = 0; y + 1 < t.height(); y += 2)
    for (int x = 0; x + 1 < t.width(); x += 2) {
      sum += std::abs(t.At(x + 1, y) - t.At(x, y)) + std::abs(t.At(x, y + 1) - t.At(x, y));
      n += 2;
    }
  return sum / n;
}

// Fraction of texels further than 20 grey levels from the mean: the area covered by shapes.
double ShapeFraction(const Texture& t) {
  double mean = 0.0;
  for (int y = 0; y < t.height(); ++y)
    for (int x = 0; x < t.width(); ++x) mean += t.At(x, y);
  mean /= static_cast<double>(t.width()) * t.height();
  long far = 0;
  for (int y = 0; y < t.height(); ++y)
    for (int x = 0; x < t.width(); ++x) far += std::abs(t.At(x, y) - mean) > 20.0;
  return static_cast<double>(far) / (static_cast<double>(t.width()) * t.height());
}

TEST(LowTextureRoom, WallsNearlyUniformWithFewShapesAndBoxesAsInTheRoom) {
  const Scene room = Scene::MakeRoom(3, 0.01), low = Scene::MakeLowTextureRoom(3, 0.01);
  ASSERT_EQ(room.faces().size(), low.faces().size());
  for (size_t i = 0; i < 6; ++i) {  // the room's walls, floor and ceiling
    const Texture &a = room.textures()[room.faces()[i].texture], &b = low.textures()[low.faces()[i].texture];
    EXPECT_LT(MeanGradient(b), 0.1 * MeanGradient(a)) << "face " << i;
    EXPECT_LT(ShapeFraction(b), 0.1) << "face " << i;
    EXPECT_GT(ShapeFraction(b), 0.0) << "face " << i;  // a few structures, not blank
  }
  for (size_t i = 6; i < room.faces().size(); ++i) {  // the boxes: the same texture
    const Texture &a = room.textures()[room.faces()[i].texture], &b = low.textures()[low.faces()[i].texture];
    ASSERT_EQ(a.width(), b.width());
    for (int y = 0; y < a.height(); y += 7)
      for (int x = 0; x < a.width(); x += 7) ASSERT_EQ(a.At(x, y), b.At(x, y)) << "face " << i;
  }
}

TEST(LowTextureRoom, SceneNamesParseAndUnknownNamesFail) {
  EXPECT_EQ(ParseSceneKind("room"), SceneKind::kRoom);
  EXPECT_EQ(ParseSceneKind("low_texture"), SceneKind::kLowTexture);
  EXPECT_EQ(ToString(SceneKind::kLowTexture), "low_texture");
  EXPECT_THROW(ParseSceneKind("dark"), ConfigError);
}

TEST(ExposureJumps, GainHeldTwoSecondsThenStepsByAtLeastTwo) {
  SimOptions o;
  o.exposure_jumps = true;
  int steps = 0;
  for (int k = 0; k < 480; ++k) {  // frame pairs 50 ms apart, off the 2 s grid
    const double a = 0.025 + 0.05 * k, b = a + 0.05;
    const double r = std::max(ImageGain(o, a), ImageGain(o, b)) / std::min(ImageGain(o, a), ImageGain(o, b));
    const bool boundary = std::floor(a / 2.0) != std::floor(b / 2.0);
    EXPECT_EQ(r != 1.0, boundary) << "t " << a;
    if (!boundary) continue;
    EXPECT_GE(r, 2.0) << "t " << a;
    ++steps;
  }
  EXPECT_EQ(steps, 12);  // at 2, 4, ..., 24 s
  EXPECT_DOUBLE_EQ(ImageGain(SimOptions(), 5.0), 1.0);
}

TEST(LowLight, GainIsTheOptionAndOutOfRangeGainsAreRejected) {
  SimOptions o;
  o.low_light = true;
  EXPECT_DOUBLE_EQ(ImageGain(o, 3.0), 0.25);
  o.low_light_gain = 0.3;
  EXPECT_DOUBLE_EQ(ImageGain(o, 3.0), 0.3);
  EXPECT_EQ(o.Check(), "");
  o.low_light_gain = 0.0;
  EXPECT_NE(o.Check(), "");
  o.low_light_gain = 1.5;
  EXPECT_NE(o.Check(), "");
}

}  // namespace
}  // namespace dkvins::sim
