#include "loop/vocabulary_io.h"

#include <chrono>
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_paths.h"

namespace dkvins::loop {
namespace {

Vocabulary SmallVocabulary() {
  std::mt19937 rng(9);
  std::vector<DescriptorSet> docs;
  for (int d = 0; d < 20; ++d) {
    DescriptorSet s(256, 100);
    for (auto& w : s.data()) w = (static_cast<std::uint64_t>(rng()) << 32) | rng();
    docs.push_back(std::move(s));
  }
  VocabularyOptions o;
  o.k = 6;
  o.levels = 3;
  o.descriptor_name = "orb";
  return Vocabulary::Train(docs, o);
}

void PutU64(std::string* s, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) (*s)[at + i] = static_cast<char>((v >> (8 * i)) & 0xff);
}
void PutU32(std::string* s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*s)[at + i] = static_cast<char>((v >> (8 * i)) & 0xff);
}
// Rewrites the payload checksum so that a structural corruption gets past the checksum.
void FixChecksum(std::string* s) { PutU64(s, 48, Fnv1a64(s->data() + 64, s->size() - 64)); }

std::string LoadError(const std::string& bytes) {
  try {
    DeserializeVocabulary(bytes, "voc.bin");
  } catch (const DataError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(VocabularyIo, RoundTripIsBitExact) {
  const Vocabulary voc = SmallVocabulary();
  const std::string bytes = SerializeVocabulary(voc);
  const Vocabulary back = DeserializeVocabulary(bytes, "mem");
  EXPECT_EQ(SerializeVocabulary(back), bytes);
  EXPECT_EQ(back.data().centroids, voc.data().centroids);
  EXPECT_EQ(back.data().word_nodes, voc.data().word_nodes);
  ASSERT_EQ(back.num_nodes(), voc.num_nodes());
  for (std::size_t i = 0; i < voc.num_nodes(); ++i) {
    const VocabularyNode &a = voc.data().nodes[i], &b = back.data().nodes[i];
    EXPECT_EQ(a.parent, b.parent);
    EXPECT_EQ(a.first_child, b.first_child);
    EXPECT_EQ(a.num_children, b.num_children);
    EXPECT_EQ(a.depth, b.depth);
    EXPECT_EQ(a.word, b.word);
    EXPECT_EQ(a.weight, b.weight);
  }
  EXPECT_EQ(back.data().descriptor_name, "orb");
  EXPECT_EQ(back.data().training_images, 20u);
  EXPECT_EQ(back.data().training_descriptors, 2000u);

  const std::string path = (test::ScratchDir() / "voc.bin").string();
  SaveVocabulary(voc, path);
  EXPECT_EQ(SerializeVocabulary(LoadVocabulary(path)), bytes);
}

TEST(VocabularyIo, EachCorruptionGivesItsClearError) {
  const std::string good = SerializeVocabulary(SmallVocabulary());
  auto expect = [&](std::string bytes, const std::string& phrase) {
    const std::string e = LoadError(bytes);
    EXPECT_NE(e.find("voc.bin: "), std::string::npos) << e;
    EXPECT_NE(e.find(phrase), std::string::npos) << "expected '" << phrase << "' in: " << e;
  };
  expect(good.substr(0, 30), "truncated");
  expect(good.substr(0, good.size() - 100), "truncated");
  std::string s = good;
  s[0] = 'X';
  expect(s, "bad magic");
  s = good;
  PutU32(&s, 8, 2);
  expect(s, "unsupported version 2");
  s = good;
  s[good.size() / 2] ^= 0x10;
  expect(s, "checksum mismatch");
  s = good;
  PutU32(&s, 12, 100);
  expect(s, "absurd descriptor bits 100");
  s = good;
  PutU32(&s, 16, 1);
  expect(s, "absurd branching factor");
  s = good;
  PutU32(&s, 20, 1000);
  expect(s, "absurd depth");
  s = good;
  PutU64(&s, 24, 1ull << 60);  // would be a huge allocation
  expect(s, "absurd node count");
  s = good;
  PutU64(&s, 32, 0);
  expect(s, "absurd word count");
  s = good;
  PutU64(&s, 40, 1ull << 62);
  expect(s, "truncated");
  expect(good + "junk", "trailing bytes");
  // Structurally wrong but with a valid checksum: the first child's parent points forward.
  s = good;
  const std::size_t name_len = 3, record = 4 + 4 + 8 + 32;
  PutU32(&s, 64 + 20 + name_len + record, 5);
  FixChecksum(&s);
  expect(s, "parent 5 does not precede it");
  // A leaf whose word id is out of range.
  s = good;
  const std::size_t last = s.size() - record;
  PutU32(&s, last + 4, 1u << 30);
  FixChecksum(&s);
  expect(s, "word id");

  EXPECT_THROW(LoadVocabulary((test::ScratchDir() / "missing.bin").string()), DataError);
  try {
    LoadVocabulary("/nonexistent/voc.bin");
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/voc.bin: vocabulary file not found"), std::string::npos);
  }
}

TEST(VocabularyIo, DefaultVocabularyLoads) {
  const auto path = test::BinaryDir() / "vocab" / "orb_default.bin";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " absent (built by the build: target vocab_default)";
  const Vocabulary voc = LoadVocabulary(path.string());
  EXPECT_EQ(voc.k(), 10);
  EXPECT_EQ(voc.levels(), 4);
  EXPECT_EQ(voc.descriptor_bits(), 256);
  EXPECT_EQ(voc.data().descriptor_name, "orb");
  EXPECT_GT(voc.size(), 5000u);
  // The simulated 3 s scene always (61 images), plus the 95-frame real slice where it is present.
  const bool with_real = std::filesystem::exists(test::SharedDir() / "data" / "euroc_v101_micro" / "mav0" / "cam0" / "data.csv");
  EXPECT_GT(voc.data().training_images, with_real ? 95u : 50u);
}

}  // namespace
}  // namespace dkvins::loop
