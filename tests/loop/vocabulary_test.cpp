#include "loop/vocabulary.h"

#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/error.h"
#include "loop/vocabulary_io.h"

namespace dkvins::loop {
namespace {

DescriptorSet RandomSet(std::size_t n, int bits, std::mt19937& rng) {
  DescriptorSet s(bits, n);
  for (auto& w : s.data()) w = (static_cast<std::uint64_t>(rng()) << 32) | rng();
  return s;
}

// Splits one set into documents of `per_doc` descriptors.
std::vector<DescriptorSet> AsDocuments(const DescriptorSet& all, std::size_t per_doc) {
  std::vector<DescriptorSet> docs;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (i % per_doc == 0) docs.emplace_back(all.bits());
    docs.back().Append(all[i]);
  }
  return docs;
}

// Descriptors near `centers` (each bit flipped with probability p).
DescriptorSet Noisy(const DescriptorSet& centers, std::size_t per_center, double p, std::mt19937& rng) {
  DescriptorSet s(centers.bits());
  std::bernoulli_distribution flip(p);
  std::vector<std::uint64_t> d(static_cast<std::size_t>(centers.words()));
  for (std::size_t c = 0; c < centers.size(); ++c)
    for (std::size_t i = 0; i < per_center; ++i) {
      for (int w = 0; w < centers.words(); ++w) {
        d[w] = centers[c][w];
        for (int b = 0; b < 64; ++b)
          if (flip(rng)) d[w] ^= 1ull << b;
      }
      s.Append(d.data());
    }
  return s;
}

TEST(Vocabulary, TreeHasTheConfiguredShape) {
  std::mt19937 rng(1);
  const DescriptorSet all = RandomSet(6000, 256, rng);
  VocabularyOptions o;
  o.k = 3;
  o.levels = 4;
  const Vocabulary voc = Vocabulary::Train(AsDocuments(all, 100), o);
  EXPECT_EQ(voc.k(), 3);
  EXPECT_EQ(voc.levels(), 4);
  EXPECT_EQ(voc.size(), 81u);           // 3^4 words: every cluster of random data is populated
  EXPECT_EQ(voc.num_nodes(), 1u + 3 + 9 + 27 + 81);
  for (const VocabularyNode& n : voc.data().nodes) {
    if (n.num_children > 0) {
      EXPECT_EQ(n.num_children, 3u);
    } else {
      EXPECT_EQ(n.depth, 4u);
    }
  }
  EXPECT_EQ(voc.data().training_images, 60u);
  EXPECT_EQ(voc.data().training_descriptors, 6000u);

  o.k = 10;
  o.levels = 2;
  EXPECT_EQ(Vocabulary::Train(AsDocuments(RandomSet(20000, 128, rng), 500), o).size(), 100u);
}

TEST(Vocabulary, CentroidsAreBitwiseMajoritiesOfTheirDescriptors) {
  // Well-separated groups: k-majority converges, so every node's centroid is the bitwise
  // majority of exactly the training descriptors whose path passes through that node.
  std::mt19937 rng(2);
  const DescriptorSet centers = RandomSet(12, 256, rng);
  const DescriptorSet all = Noisy(centers, 40, 0.08, rng);
  VocabularyOptions o;
  o.k = 3;
  o.levels = 3;
  o.max_iterations = 50;
  std::vector<WordId> leaf;
  const Vocabulary voc = Vocabulary::Train(AsDocuments(all, 30), o, &leaf);
  ASSERT_EQ(leaf.size(), all.size());
  const auto& nodes = voc.data().nodes;
  std::vector<std::vector<std::uint32_t>> members(nodes.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    for (NodeId n = voc.WordNode(leaf[i]); n != 0; n = nodes[n].parent) members[n].push_back(static_cast<std::uint32_t>(i));
  std::vector<std::uint64_t> maj(4);
  for (NodeId n = 1; n < nodes.size(); ++n) {
    ASSERT_FALSE(members[n].empty()) << "node " << n;
    BitwiseMajority(all, members[n], maj.data());
    for (int w = 0; w < 4; ++w) EXPECT_EQ(voc.data().centroids[n][w], maj[w]) << "node " << n;
  }
}

TEST(Vocabulary, TrainingDescriptorLandsInItsOwnLeaf) {
  std::mt19937 rng(3);
  const DescriptorSet all = RandomSet(3000, 256, rng);
  VocabularyOptions o;
  o.k = 10;
  o.levels = 4;  // depth-3 clusters have ~3 members: split into one leaf per descriptor
  std::vector<WordId> leaf;
  const Vocabulary voc = Vocabulary::Train(AsDocuments(all, 100), o, &leaf);
  for (std::size_t i = 0; i < all.size(); ++i) ASSERT_EQ(voc.Quantize(all[i]), leaf[i]) << i;
  // Small clusters end in one leaf per distinct descriptor: its centroid is the descriptor.
  int exact = 0;
  for (std::size_t i = 0; i < all.size(); ++i)
    exact += HammingDistance(voc.data().centroids[voc.WordNode(leaf[i])], all[i], 4) == 0;
  EXPECT_GT(exact, 2500);  // 3000 random descriptors in ~1000 leaves: most leaves are singletons
}

TEST(Vocabulary, DeterministicForASeedAndIndependentOfThreads) {
  std::mt19937 rng(4);
  const auto docs = AsDocuments(RandomSet(12000, 256, rng), 120);  // > 8192: the root level uses the threads
  VocabularyOptions o;
  o.k = 8;
  o.levels = 3;
  const std::string a = SerializeVocabulary(Vocabulary::Train(docs, o));
  EXPECT_EQ(a, SerializeVocabulary(Vocabulary::Train(docs, o)));
  o.threads = 3;
  EXPECT_EQ(a, SerializeVocabulary(Vocabulary::Train(docs, o)));
  o.threads = 1;
  o.seed = 2;
  EXPECT_NE(a, SerializeVocabulary(Vocabulary::Train(docs, o)));
}

TEST(Vocabulary, TfIdfOnAHandComputedCase) {
  // Three distinct descriptors A, B, C (far apart) in four documents; k = 4, L = 1 -> one word
  // each. N = 4; A is in D1, D2; B in D1, D3; C in D2, D3, D4.
  DescriptorSet abc(64, 3);
  abc[0][0] = 0;
  abc[1][0] = 0xffffffffull;
  abc[2][0] = ~0ull;
  auto doc = [&](std::initializer_list<int> ids) {
    DescriptorSet d(64);
    for (int i : ids) d.Append(abc[i]);
    return d;
  };
  const std::vector<DescriptorSet> docs = {doc({0, 0, 1}), doc({0, 2}), doc({1, 2, 2}), doc({2})};
  VocabularyOptions o;
  o.k = 4;
  o.levels = 1;
  const Vocabulary voc = Vocabulary::Train(docs, o);
  ASSERT_EQ(voc.size(), 3u);
  const WordId wa = voc.Quantize(abc[0]), wb = voc.Quantize(abc[1]), wc = voc.Quantize(abc[2]);
  EXPECT_EQ(std::set<WordId>({wa, wb, wc}).size(), 3u);
  EXPECT_DOUBLE_EQ(voc.WordWeight(wa), std::log(4.0 / 2.0));
  EXPECT_DOUBLE_EQ(voc.WordWeight(wb), std::log(4.0 / 2.0));
  EXPECT_DOUBLE_EQ(voc.WordWeight(wc), std::log(4.0 / 3.0));
  // Query {A, B, B, C}: v_i = (n_i / 4) * idf_i, then L1-normalized.
  BowVector bow;
  voc.Transform(doc({0, 1, 1, 2}), &bow);
  const double va = 0.25 * std::log(2.0), vb = 0.5 * std::log(2.0), vc = 0.25 * std::log(4.0 / 3.0);
  const double s = va + vb + vc;
  ASSERT_EQ(bow.size(), 3u);
  EXPECT_NEAR(bow.at(wa), va / s, 1e-12);
  EXPECT_NEAR(bow.at(wb), vb / s, 1e-12);
  EXPECT_NEAR(bow.at(wc), vc / s, 1e-12);
  // A word present in every training document has idf 0 and is left out of the vector.
  const Vocabulary v2 = Vocabulary::Train({doc({0}), doc({0, 1})}, o);
  voc.Transform(doc({0}), &bow);
  EXPECT_EQ(bow.size(), 1u);
  v2.Transform(doc({0}), &bow);
  EXPECT_TRUE(bow.empty());
  v2.Transform(doc({0, 1}), &bow);
  ASSERT_EQ(bow.size(), 1u);
  EXPECT_DOUBLE_EQ(bow.begin()->second, 1.0);
}

TEST(Vocabulary, L1Score) {
  const BowVector a = {{1, 0.5}, {2, 0.5}};
  EXPECT_DOUBLE_EQ(L1Score(a, a), 1.0);
  EXPECT_DOUBLE_EQ(L1Score(a, {{3, 0.2}, {4, 0.8}}), 0.0);
  EXPECT_DOUBLE_EQ(L1Score(a, {{2, 0.5}, {3, 0.5}}), 0.5);  // |a-b|_1 = 0.5 + 0 + 0.5
  EXPECT_DOUBLE_EQ(L1Score(a, {{1, 3.0}, {2, 3.0}}), 1.0);  // normalizes
  EXPECT_DOUBLE_EQ(L1Score({{1, 0.25}, {2, 0.75}}, {{1, 0.75}, {2, 0.25}}), 0.5);
  EXPECT_DOUBLE_EQ(L1Score(a, {}), 0.0);
}

TEST(Vocabulary, FeatureVectorIsADirectIndexAtTheRequestedLevel) {
  std::mt19937 rng(5);
  const DescriptorSet all = RandomSet(5000, 256, rng);
  VocabularyOptions o;
  o.k = 5;
  o.levels = 4;
  const Vocabulary voc = Vocabulary::Train(AsDocuments(all, 100), o);
  DescriptorSet query(256);
  for (std::size_t i = 0; i < 300; ++i) query.Append(all[i * 7]);
  for (int up : {0, 1, 3, 9}) {
    BowVector bow;
    FeatureVector fv;
    voc.Transform(query, &bow, &fv, up);
    std::set<std::uint32_t> seen;
    for (const auto& [node, idx] : fv) {
      const VocabularyNode& n = voc.data().nodes[node];
      if (n.num_children > 0) {
        EXPECT_EQ(static_cast<int>(n.depth), std::max(1, 4 - up));
      }
      for (std::uint32_t i : idx) {
        EXPECT_TRUE(seen.insert(i).second);
        // The node is on the descriptor's path.
        NodeId leaf_node = voc.WordNode(voc.Quantize(query[i]));
        while (leaf_node != node && leaf_node != 0) leaf_node = voc.data().nodes[leaf_node].parent;
        EXPECT_EQ(leaf_node, node);
      }
    }
    EXPECT_EQ(seen.size(), query.size());
  }
}

TEST(Vocabulary, BadInputThrows) {
  VocabularyOptions o;
  o.k = 1;
  std::mt19937 rng(6);
  const auto docs = AsDocuments(RandomSet(100, 256, rng), 10);
  EXPECT_THROW(Vocabulary::Train(docs, o), ConfigError);
  o.k = 10;
  EXPECT_THROW(Vocabulary::Train({}, o), DataError);
  EXPECT_THROW(Vocabulary::Train({DescriptorSet(256, 3), DescriptorSet(128, 3)}, o), DataError);
  const Vocabulary voc = Vocabulary::Train(docs, o);
  BowVector bow;
  EXPECT_THROW(voc.Transform(DescriptorSet(128, 2), &bow), DataError);
  voc.Transform(DescriptorSet(256), &bow);
  EXPECT_TRUE(bow.empty());
}

}  // namespace
}  // namespace dkvins::loop
