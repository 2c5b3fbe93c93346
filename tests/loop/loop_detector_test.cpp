// Loop detector on synthetic keyframes: known 3D points seen from two poses with slightly
// perturbed descriptors; verification must recover the relative pose, reject another place,
// and the query must respect the exclusion of recent keyframes.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "loop/loop_detector.h"

namespace dkvins::loop {
namespace {

struct Scene {
  std::vector<Vec3> p_W;
  DescriptorSet desc{256};
};

Scene MakeScene(std::mt19937* rng, int n) {
  Scene s;
  std::uniform_real_distribution<double> u(-2, 2), z(3, 6);
  std::uniform_int_distribution<std::uint64_t> bits;
  for (int i = 0; i < n; ++i) {
    s.p_W.emplace_back(u(*rng), u(*rng), z(*rng));
    std::uint64_t d[4] = {bits(*rng), bits(*rng), bits(*rng), bits(*rng)};
    s.desc.Append(d);
  }
  return s;
}

// Keyframe at T_W_B seeing the scene: 2D from projection, 3D in the body frame, descriptors
// with `flips` random bits flipped.
LoopKeyframe Observe(const Scene& s, const SE3& T_W_B, const CameraCalibration& cam, int flips, std::mt19937* rng,
                     const Vocabulary& voc, int id) {
  LoopKeyframe k;
  k.id = id;
  k.T_W_B_odom = T_W_B;
  k.descriptors = DescriptorSet(256);
  std::uniform_int_distribution<int> bit(0, 255);
  const SE3 T_C_W = (T_W_B * cam.T_B_C).Inverse();
  for (size_t i = 0; i < s.p_W.size(); ++i) {
    const Vec3 pc = T_C_W * s.p_W[i];
    if (pc.z() < 0.5) continue;
    k.xy.push_back(pc.head<2>() / pc.z());
    k.uv.push_back(k.xy.back());
    k.has_point.push_back(1);
    k.p_B.push_back(T_W_B.Inverse() * s.p_W[i]);
    std::uint64_t d[4];
    for (int w = 0; w < 4; ++w) d[w] = s.desc[i][w];
    for (int f = 0; f < flips; ++f) {
      const int b = bit(*rng);
      d[b / 64] ^= 1ull << (b % 64);
    }
    k.descriptors.Append(d);
  }
  voc.Transform(k.descriptors, &k.bow, &k.fv, 2);
  return k;
}

class LoopDetectorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    rng_.seed(5);
    place_a_ = MakeScene(&rng_, 300);
    place_b_ = MakeScene(&rng_, 300);
    std::vector<DescriptorSet> docs = {place_a_.desc, place_b_.desc};
    VocabularyOptions vo;
    vo.k = 6;
    vo.levels = 3;
    voc_ = Vocabulary::Train(docs, vo);
    cam_.T_B_C = SE3(so3::ExpQuat(Vec3(0.02, -0.03, 1.5)), Vec3(0.05, -0.02, 0.01));
  }
  std::mt19937 rng_;
  Scene place_a_, place_b_;
  Vocabulary voc_;
  CameraCalibration cam_;
};

TEST_F(LoopDetectorTest, VerificationRecoversRelativePose) {
  const SE3 T_W_A(so3::ExpQuat(Vec3(0.01, 0.02, 0.1)), Vec3(0.1, 0.0, 0.0));
  const SE3 T_W_Q(so3::ExpQuat(Vec3(-0.02, 0.05, -0.15)), Vec3(0.4, -0.2, 0.1));
  const LoopKeyframe cand = Observe(place_a_, T_W_A, cam_, 4, &rng_, voc_, 0);
  const LoopKeyframe query = Observe(place_a_, T_W_Q, cam_, 4, &rng_, voc_, 40);
  LoopDetector det({}, cam_);
  std::string why;
  const auto m = det.Verify(query, cand, &why);
  ASSERT_TRUE(m) << why;
  const SE3 expected = T_W_A.Inverse() * T_W_Q;
  EXPECT_LT((m->T_candidate_query.t() - expected.t()).norm(), 1e-6);
  EXPECT_LT(so3::Log(Mat3(m->T_candidate_query.R().transpose() * expected.R())).norm(), 1e-6);
  EXPECT_GT(m->inliers, 200);
  // The reverse direction (candidate 2D against query 3D) gives the same pose.
  LoopKeyframe cand2d = cand;
  std::fill(cand2d.has_point.begin(), cand2d.has_point.end(), 0);
  const auto m2 = det.Verify(query, cand2d, &why);
  ASSERT_TRUE(m2) << why;
  EXPECT_LT((m2->T_candidate_query.t() - expected.t()).norm(), 1e-6);
}

TEST_F(LoopDetectorTest, OtherPlaceIsRejected) {
  const LoopKeyframe cand = Observe(place_b_, SE3(), cam_, 4, &rng_, voc_, 0);
  const LoopKeyframe query = Observe(place_a_, SE3(), cam_, 4, &rng_, voc_, 40);
  LoopDetector det({}, cam_);
  std::string why;
  EXPECT_FALSE(det.Verify(query, cand, &why));
  // Reasons read "<stage>: <numbers>"; stats.json counts them by stage.
  const std::string stage = why.substr(0, why.find(':'));
  EXPECT_TRUE(stage == "descriptor matches" || stage == "fundamental" || stage == "PnP" ||
              stage == "relative translation")
      << why;
}

TEST_F(LoopDetectorTest, ProcessFindsConsistentLoopAndExcludesRecent) {
  LoopDetectorOptions o;
  o.exclude_recent = 7;  // place B (3-9) can never match itself
  LoopDetector det(o, cam_);
  BowDatabase db;
  std::vector<LoopKeyframe> kfs;
  // Keyframes 0-2 see place A, 3-9 place B; then 10 sees A again.
  for (int i = 0; i < 10; ++i) {
    const SE3 T(so3::ExpQuat(Vec3(0, 0, 0.01 * i)), Vec3(0.02 * i, 0, 0));
    kfs.push_back(Observe(i < 3 ? place_a_ : place_b_, T, cam_, 6, &rng_, voc_, i));
    const auto m = det.Process(kfs.back(), kfs, &db, i - o.exclude_recent);
    EXPECT_FALSE(m) << "keyframe " << i << " matched recent keyframe " << m->candidate;
  }
  kfs.push_back(Observe(place_a_, SE3(Quat::Identity(), Vec3(0.05, 0, 0)), cam_, 6, &rng_, voc_, 10));
  const auto m = det.Process(kfs.back(), kfs, &db, 10 - o.exclude_recent);
  ASSERT_TRUE(m);
  EXPECT_LE(m->candidate, 2);
  EXPECT_EQ(db.Size(), 11u);
  EXPECT_EQ(det.stats().verified, 1);
}

// Monocular-like keyframes (3D points for only 30 of ~300 corners): the fundamental-matrix gate
// runs before PnP (auto), accepts the true loop and rejects a candidate whose 2D observations
// do not correspond to the query's, which PnP against its (intact) 3D points would accept.
TEST_F(LoopDetectorTest, FundamentalGateForSparseDepth) {
  const SE3 T_W_A(so3::ExpQuat(Vec3(0.01, 0.02, 0.1)), Vec3(0.1, 0.0, 0.0));
  const SE3 T_W_Q(so3::ExpQuat(Vec3(-0.02, 0.05, -0.15)), Vec3(0.4, -0.2, 0.1));
  LoopKeyframe cand = Observe(place_a_, T_W_A, cam_, 4, &rng_, voc_, 0);
  LoopKeyframe query = Observe(place_a_, T_W_Q, cam_, 4, &rng_, voc_, 40);
  for (size_t k = 30; k < cand.has_point.size(); ++k) cand.has_point[k] = 0;
  std::fill(query.has_point.begin(), query.has_point.end(), 0);
  LoopDetector det({}, cam_);
  std::string why;
  const auto m = det.Verify(query, cand, &why);
  ASSERT_TRUE(m) << why;
  EXPECT_GT(m->epipolar_inliers, 200);
  const SE3 expected = T_W_A.Inverse() * T_W_Q;
  EXPECT_LT((m->T_candidate_query.t() - expected.t()).norm(), 1e-6);

  // Candidate 2D observations shuffled (3D points and descriptors intact).
  LoopKeyframe bad = cand;
  std::shuffle(bad.xy.begin(), bad.xy.end(), rng_);
  EXPECT_FALSE(det.Verify(query, bad, &why));
  EXPECT_EQ(why.rfind("fundamental", 0), 0u) << why;
  LoopDetectorOptions never;
  never.fundamental = FundamentalCheck::kNever;
  EXPECT_TRUE(LoopDetector(never, cam_).Verify(query, bad, &why)) << "without the gate PnP accepts it: " << why;

  // Dense depth (stereo): auto skips the gate, always runs it.
  const LoopKeyframe dense = Observe(place_a_, T_W_A, cam_, 4, &rng_, voc_, 0);
  const auto md = det.Verify(query, dense, &why);
  ASSERT_TRUE(md) << why;
  EXPECT_EQ(md->epipolar_inliers, -1);
  LoopDetectorOptions always;
  always.fundamental = FundamentalCheck::kAlways;
  const auto ma = LoopDetector(always, cam_).Verify(query, dense, &why);
  ASSERT_TRUE(ma) << why;
  EXPECT_GT(ma->epipolar_inliers, 200);
}

}  // namespace
}  // namespace dkvins::loop
