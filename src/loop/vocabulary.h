// Hierarchical bag-of-words vocabulary for binary descriptors (vocabulary tree of Nister &
// Stewenius 2006, binary variant of Galvez-Lopez & Tardos, T-RO 2012 "DBoW2"):
//   - training: k-medians++ seeding + k-majority clustering, recursively to depth L;
//   - weights: TF-IDF, idf_i = log(N / N_i) over the N training documents (images);
//   - transform: descriptors -> BowVector (L1-normalized) + FeatureVector (direct index);
//   - score: L1, s(v1, v2) = 1 - 0.5 * | v1/|v1| - v2/|v2| |_1  (paper eq. 2), in [0, 1].
#pragma once
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "loop/binary_descriptor.h"

namespace dkvins::loop {

using WordId = std::uint32_t;
using NodeId = std::uint32_t;
inline constexpr WordId kNoWord = std::numeric_limits<WordId>::max();

// Sparse weighted histogram of words: word id -> weight (L1-normalized, weights > 0).
using BowVector = std::map<WordId, double>;
// Direct index: node id (at `levels_up` above the leaves) -> indices of the descriptors of the
// transformed set that passed through it, increasing. Matching then only compares descriptors
// under the same node (paper sec. V-C).
using FeatureVector = std::map<NodeId, std::vector<std::uint32_t>>;

// L1 score of two BowVectors (normalizes internally; 0 when either is empty). 1 = identical.
double L1Score(const BowVector& a, const BowVector& b);

struct VocabularyOptions {
  int k = 10;                  // branching factor, >= 2
  int levels = 5;              // depth L, >= 1; at most k^L words
  int max_iterations = 10;     // k-majority iterations per node (stops earlier when stable)
  unsigned seed = 1;           // std::mt19937 seed of the k-medians++ seeding
  int threads = 1;             // assignment threads; the result does not depend on it
  std::string descriptor_name; // what was trained on, e.g. "orb" or "aliked-bin" (stored in the file)
  std::string Check() const;   // "" when valid
};

// One node of the tree. Node 0 is the root (no centroid). The children of a node have
// consecutive ids [first_child, first_child + num_children); leaves are words.
struct VocabularyNode {
  NodeId parent = 0;
  NodeId first_child = 0;
  std::uint32_t num_children = 0;
  std::uint32_t depth = 0;  // root 0
  WordId word = kNoWord;    // leaves only
  double weight = 0.0;      // idf of the word (leaves only)
};

// The plain content of a vocabulary (what the file stores).
struct VocabularyData {
  int k = 0, levels = 0;
  std::vector<VocabularyNode> nodes;
  DescriptorSet centroids;           // one per node (root's is zero)
  std::vector<NodeId> word_nodes;    // word id -> node id
  std::uint64_t training_images = 0, training_descriptors = 0;
  std::string descriptor_name;
  // "" when consistent (tree shape, ids, sizes), else what is wrong.
  std::string Check() const;
};

class Vocabulary {
 public:
  Vocabulary() = default;
  // Validates (DataError with VocabularyData::Check()'s message otherwise).
  explicit Vocabulary(VocabularyData data);

  // Trains on `documents` (one DescriptorSet per training image, all with the same bits).
  // Throws ConfigError for bad options, DataError for no descriptors or mixed sizes.
  // `leaf_of_descriptor`, when given, receives the word of every training descriptor in
  // document order (the leaf of its final cluster).
  static Vocabulary Train(const std::vector<DescriptorSet>& documents, const VocabularyOptions& options,
                          std::vector<WordId>* leaf_of_descriptor = nullptr);

  bool empty() const { return data_.word_nodes.empty(); }
  int k() const { return data_.k; }
  int levels() const { return data_.levels; }
  int descriptor_bits() const { return data_.centroids.bits(); }
  std::size_t size() const { return data_.word_nodes.size(); }  // number of words
  std::size_t num_nodes() const { return data_.nodes.size(); }
  const VocabularyData& data() const { return data_; }
  double WordWeight(WordId w) const { return data_.nodes[data_.word_nodes[w]].weight; }
  NodeId WordNode(WordId w) const { return data_.word_nodes[w]; }
  // Bytes held by the tree (nodes + centroids + word table).
  std::size_t MemoryBytes() const;

  // Word of one descriptor (greedy descent, nearest child by Hamming distance, ties -> lower
  // id). *node_at_level (optional): the node at depth max(1, levels - levels_up) on the path,
  // or the leaf when the leaf is shallower.
  WordId Quantize(const std::uint64_t* d, int levels_up = 0, NodeId* node_at_level = nullptr) const;

  // TF-IDF BowVector of a set of descriptors (tf = n_iw / n_i), L1-normalized; fv (optional)
  // gets the direct index at `levels_up`. DataError when the descriptor bits differ from the
  // vocabulary's (an empty set gives empty vectors).
  void Transform(const DescriptorSet& descriptors, BowVector* bow, FeatureVector* fv = nullptr,
                 int levels_up = 0) const;
  double Score(const BowVector& a, const BowVector& b) const { return L1Score(a, b); }

 private:
  VocabularyData data_;
};

}  // namespace dkvins::loop
