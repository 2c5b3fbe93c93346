#include "loop/bow_database.h"

#include <algorithm>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/euroc_dataset.h"
#include "loop/keyframe_describer.h"
#include "loop/vocabulary_io.h"
#include "support/test_paths.h"

namespace dkvins::loop {
namespace {

BowVector RandomBow(std::mt19937& rng, int words, int vocabulary) {
  BowVector v;
  std::uniform_int_distribution<int> w(0, vocabulary - 1);
  std::uniform_real_distribution<double> x(0.1, 1.0);
  while (static_cast<int>(v.size()) < words) v[static_cast<WordId>(w(rng))] = x(rng);
  double s = 0.0;
  for (auto& [k, y] : v) s += y;
  for (auto& [k, y] : v) y /= s;
  return v;
}

TEST(BowDatabase, QueryScoresEqualTheL1ScoreAndAreSorted) {
  std::mt19937 rng(1);
  BowDatabase db;
  std::vector<BowVector> bows;
  for (int e = 0; e < 60; ++e) {
    bows.push_back(RandomBow(rng, 40, 300));
    db.Add(e * 2, bows.back(), {{static_cast<NodeId>(e), {0u, 1u}}});
  }
  EXPECT_EQ(db.Size(), 60u);
  const BowVector q = RandomBow(rng, 40, 300);
  const auto res = db.Query(q, 0);
  // Every entry sharing a word with q appears once, with the brute-force L1 score.
  int sharing = 0;
  for (int e = 0; e < 60; ++e) sharing += L1Score(q, bows[e]) > 0.0;
  ASSERT_EQ(static_cast<int>(res.size()), sharing);
  for (std::size_t i = 0; i < res.size(); ++i) {
    EXPECT_NEAR(res[i].score, L1Score(q, bows[static_cast<std::size_t>(res[i].entry / 2)]), 1e-12);
    if (i > 0) {
      EXPECT_GE(res[i - 1].score, res[i].score);
    }
  }
  // The query of an entry's own vector finds it first with score 1.
  const auto self = db.Query(bows[17], 5);
  ASSERT_EQ(self.size(), 5u);
  EXPECT_EQ(self[0].entry, 34);
  EXPECT_NEAR(self[0].score, 1.0, 1e-12);
  EXPECT_EQ(db.Features(34).at(17), (std::vector<std::uint32_t>{0, 1}));
}

TEST(BowDatabase, QueryExcludesRecentEntriesAndLowScores) {
  std::mt19937 rng(2);
  BowDatabase db;
  std::vector<BowVector> bows;
  for (int e = 0; e < 30; ++e) {
    bows.push_back(RandomBow(rng, 30, 100));
    db.Add(e, bows.back());
  }
  const auto res = db.Query(bows[25], 0, 20);
  ASSERT_FALSE(res.empty());
  for (const QueryResult& r : res) EXPECT_LT(r.entry, 20);
  const auto all = db.Query(bows[25], 0);
  EXPECT_EQ(all[0].entry, 25);
  const auto high = db.Query(bows[25], 0, INT64_MAX, 0.5);
  for (const QueryResult& r : high) EXPECT_GE(r.score, 0.5);
  EXPECT_LT(high.size(), all.size());
  EXPECT_EQ(db.Query(bows[25], 3).size(), 3u);
  EXPECT_TRUE(db.Query({}, 3).empty());
  EXPECT_THROW(db.Add(5, bows[0]), DataError);
  EXPECT_THROW(db.Bow(99), DataError);
  db.Clear();
  EXPECT_EQ(db.Size(), 0u);
  EXPECT_TRUE(db.Query(bows[25], 3).empty());
}

TEST(BowDatabase, SaveLoadRoundTripAndCorruption) {
  std::mt19937 rng(3);
  BowDatabase db;
  for (int e = 0; e < 40; ++e)
    db.Add(100 + e, RandomBow(rng, 25, 200), {{7u, {1u, 5u}}, {static_cast<NodeId>(e), {2u}}});
  std::stringstream a;
  db.Save(a);
  const std::string bytes = a.str();
  BowDatabase back;
  std::istringstream in(bytes);
  back.Load(in, "map.bin");
  std::stringstream b;
  back.Save(b);
  EXPECT_EQ(b.str(), bytes);
  EXPECT_EQ(back.Entries(), db.Entries());
  const BowVector q = RandomBow(rng, 25, 200);
  const auto r1 = db.Query(q, 10), r2 = back.Query(q, 10);
  ASSERT_EQ(r1.size(), r2.size());
  for (std::size_t i = 0; i < r1.size(); ++i) {
    EXPECT_EQ(r1[i].entry, r2[i].entry);
    EXPECT_EQ(r1[i].score, r2[i].score);
  }
  auto error = [](const std::string& s) -> std::string {
    BowDatabase d;
    std::istringstream is(s);
    try {
      d.Load(is, "map.bin");
    } catch (const DataError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_NE(error(bytes.substr(0, 10)).find("map.bin: truncated"), std::string::npos);
  EXPECT_NE(error(bytes.substr(0, bytes.size() - 3)).find("map.bin: truncated"), std::string::npos);
  std::string s = bytes;
  s[1] = 'Q';
  EXPECT_NE(error(s).find("bad magic"), std::string::npos);
  s = bytes;
  s[bytes.size() - 20] ^= 1;
  EXPECT_NE(error(s).find("checksum"), std::string::npos);
  s = bytes;
  s[8] = 9;
  EXPECT_NE(error(s).find("unsupported keyframe database version 9"), std::string::npos);
  s = bytes;
  for (int i = 12; i < 20; ++i) s[static_cast<std::size_t>(i)] = '\x7f';  // absurd payload size
  EXPECT_NE(error(s).find("truncated"), std::string::npos);
}

// Real images: frames of the micro EuRoC slice queried against the slice and a different
// (simulated) scene rank their allowed neighbours above the other scene.
TEST(BowDatabase, RealFramesRankTheirNeighboursAboveAnotherScene) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const auto voc_path = test::BinaryDir() / "vocab" / "orb_default.bin";
  const auto sim_dir = test::BinaryDir() / "vocab" / "sim_scene";
  if (!std::filesystem::exists(voc_path) || !std::filesystem::exists(sim_dir))
    GTEST_SKIP() << "default vocabulary / sim scene absent (ctest fixture loop.fixture.*)";
  const Vocabulary voc = LoadVocabulary(voc_path.string());
  frontend::FrontendOptions fo;
  const KeyframeDescriber describer(fo);
  auto bows_of = [&](const std::filesystem::path& dir) {
    const io::EurocDataset ds = io::EurocDataset::Open(dir.string());
    std::vector<BowVector> out;
    for (const io::StereoFrameRef& f : ds.frames()) {
      cv::Mat left;
      if (!ds.LoadImages(f, &left, nullptr)) continue;
      BowVector bow;
      voc.Transform(describer.Describe(left).descriptors, &bow);
      out.push_back(std::move(bow));
    }
    return out;
  };
  const std::vector<BowVector> real = bows_of(test::SharedDir() / "data/euroc_v101_micro");
  const std::vector<BowVector> other = bows_of(sim_dir);
  ASSERT_GE(real.size(), 90u);
  ASSERT_GE(other.size(), 58u);
  BowDatabase db;
  constexpr EntryId kReal = 1000;  // real frame i has id 1000 + i; sim frames 0..
  for (std::size_t i = 0; i < other.size(); ++i) db.Add(static_cast<EntryId>(i), other[i]);
  for (std::size_t i = 0; i < real.size(); ++i) db.Add(kReal + static_cast<EntryId>(i), real[i]);
  // The micro slice is the MAV standing still before take-off (95 near-identical views): every
  // allowed real frame is a neighbour of the query, so the 20 best results are real frames, and
  // the median real score is far above the best score of the other scene.
  constexpr int kRecent = 10;
  for (int q : {30, 60, 90}) {
    const EntryId max_id = kReal + q - kRecent;
    const auto res = db.Query(real[static_cast<std::size_t>(q)], 0, max_id);
    ASSERT_GE(res.size(), 20u);
    for (const QueryResult& r : res) EXPECT_LT(r.entry, max_id);
    for (std::size_t i = 0; i < 20; ++i) EXPECT_GE(res[i].entry, kReal) << "query " << q << " rank " << i;
    double best_other = 0.0;
    std::vector<double> real_scores;
    for (const QueryResult& r : res) {
      if (r.entry < kReal) {
        best_other = std::max(best_other, r.score);
      } else {
        real_scores.push_back(r.score);
      }
    }
    ASSERT_EQ(real_scores.size(), static_cast<std::size_t>(q - kRecent));  // every allowed real frame scores
    std::nth_element(real_scores.begin(), real_scores.begin() + real_scores.size() / 2, real_scores.end());
    const double median_real = real_scores[real_scores.size() / 2];
    EXPECT_GT(median_real, 5.0 * best_other) << "query " << q;
    std::cout << "real query " << q << ": best " << res[0].entry - kReal << " (" << res[0].score << "), median real "
              << median_real << ", best other scene " << best_other << "\n";
  }
  // The simulated scene moves (0.7 m/s): a frame's best allowed match is a recent one of the same
  // scene, and all of the top 5 are from that scene.
  for (int q : {40, 48, 55}) {
    const EntryId max_id = q - kRecent;
    const auto res = db.Query(other[static_cast<std::size_t>(q)], 5, max_id);
    ASSERT_EQ(res.size(), 5u);
    for (const QueryResult& r : res) EXPECT_LT(r.entry, max_id);
    EXPECT_GE(res[0].entry, max_id - 10) << "sim query " << q;
    std::cout << "sim query " << q << ":";
    for (const QueryResult& r : res) std::cout << " " << r.entry << " (" << r.score << ")";
    std::cout << "\n";
  }
}

}  // namespace
}  // namespace dkvins::loop
