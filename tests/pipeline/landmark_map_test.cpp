// pipeline/landmark_map.h: the final map's points at their newest estimate, coloured from the
// image of their first observation (grey: r = g = b; BGR; 16-bit; no image: white).
#include <gtest/gtest.h>

#include "pipeline/landmark_map.h"

namespace dkvins::pipeline {
namespace {

KeyframeData Keyframe(FeatureId id, const Vec2& uv, const Vec3& p, bool has_point = true) {
  KeyframeData kd;
  KeyframeFeature f;
  f.id = id;
  f.uv0 = uv;
  f.has_point = has_point;
  f.p_W = p;
  kd.features.push_back(f);
  return kd;
}

TEST(LandmarkMap, GreyImageGivesEqualChannelsAndTheNewestPositionIsKept) {
  cv::Mat grey(20, 30, CV_8UC1, cv::Scalar(0));
  grey.at<std::uint8_t>(5, 7) = 123;
  cv::Mat other(20, 30, CV_8UC1, cv::Scalar(9));
  LandmarkMap map;
  map.Add(Keyframe(4, Vec2(7.2, 4.8), Vec3(1, 2, 3)), grey);  // nearest pixel (7, 5)
  map.Add(Keyframe(4, Vec2(7, 5), Vec3(1.5, 2, 3)), other);   // newer estimate, colour kept
  map.Add(Keyframe(5, Vec2(1, 1), Vec3(0, 0, 0), false), grey);  // no point: not in the map
  const auto pts = map.Points();
  ASSERT_EQ(pts.size(), 1u);
  EXPECT_EQ(pts[0].p_W, Vec3(1.5, 2, 3));
  EXPECT_EQ(pts[0].r, 123);
  EXPECT_EQ(pts[0].g, 123);
  EXPECT_EQ(pts[0].b, 123);
}

TEST(LandmarkMap, ColourComesFromTheFirstObservationThatHasAnImage) {
  cv::Mat bgr(10, 10, CV_8UC3, cv::Scalar(10, 20, 30));  // B, G, R
  LandmarkMap map;
  map.Add(Keyframe(1, Vec2(2, 2), Vec3(0, 0, 1)), cv::Mat());  // image not kept: white for now
  EXPECT_EQ(map.Points()[0].r, 255);
  map.Add(Keyframe(1, Vec2(2, 2), Vec3(0, 0, 1)), bgr);
  EXPECT_EQ(map.Points()[0].r, 30);
  EXPECT_EQ(map.Points()[0].g, 20);
  EXPECT_EQ(map.Points()[0].b, 10);
}

TEST(LandmarkMap, SixteenBitAndOutsideTheImage) {
  cv::Mat deep(4, 4, CV_16UC1, cv::Scalar(257 * 200));
  io::ColoredPoint c;
  EXPECT_TRUE(ColourAt(deep, Vec2(1, 1), &c));
  EXPECT_EQ(c.r, 200);
  EXPECT_FALSE(ColourAt(deep, Vec2(-1, 1), &c));
  EXPECT_FALSE(ColourAt(deep, Vec2(1, 3.6), &c));  // rounds to row 4
  EXPECT_FALSE(ColourAt(deep, Vec2(std::nan(""), 1), &c));
  EXPECT_FALSE(ColourAt(cv::Mat(), Vec2(0, 0), &c));
}

}  // namespace
}  // namespace dkvins::pipeline
