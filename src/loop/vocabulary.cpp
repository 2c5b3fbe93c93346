#include "loop/vocabulary.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <thread>
#include <unordered_set>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::loop {

double L1Score(const BowVector& a, const BowVector& b) {
  double sa = 0.0, sb = 0.0;
  for (const auto& [w, v] : a) sa += std::abs(v);
  for (const auto& [w, v] : b) sb += std::abs(v);
  if (sa <= 0.0 || sb <= 0.0) return 0.0;
  // Merge of the two sorted maps: sum over the union of |a_i/|a| - b_i/|b||.
  double l1 = 0.0;
  auto ia = a.begin(), ib = b.begin();
  while (ia != a.end() || ib != b.end()) {
    if (ib == b.end() || (ia != a.end() && ia->first < ib->first)) {
      l1 += std::abs(ia->second) / sa;
      ++ia;
    } else if (ia == a.end() || ib->first < ia->first) {
      l1 += std::abs(ib->second) / sb;
      ++ib;
    } else {
      l1 += std::abs(ia->second / sa - ib->second / sb);
      ++ia;
      ++ib;
    }
  }
  return std::clamp(1.0 - 0.5 * l1, 0.0, 1.0);
}

std::string VocabularyOptions::Check() const {
  if (k < 2 || k > 1000) return fmt::format("k must be in [2, 1000], got {}", k);
  if (levels < 1 || levels > 20) return fmt::format("levels must be in [1, 20], got {}", levels);
  if (std::pow(static_cast<double>(k), levels) > 1e8)
    return fmt::format("k^levels = {}^{} exceeds 1e8 words", k, levels);
  if (max_iterations < 1) return fmt::format("max_iterations must be >= 1, got {}", max_iterations);
  if (threads < 1) return fmt::format("threads must be >= 1, got {}", threads);
  return "";
}

std::string VocabularyData::Check() const {
  if (k < 2) return fmt::format("branching factor k = {} < 2", k);
  if (levels < 1) return fmt::format("levels = {} < 1", levels);
  if (nodes.empty()) return "no nodes (not even the root)";
  if (centroids.size() != nodes.size())
    return fmt::format("{} centroids for {} nodes", centroids.size(), nodes.size());
  if (nodes[0].depth != 0 || nodes[0].word != kNoWord) return "node 0 is not a root";
  std::size_t leaves = 0, children_total = 0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const VocabularyNode& n = nodes[i];
    if (i > 0) {
      if (n.parent >= i) return fmt::format("node {}: parent {} does not precede it", i, n.parent);
      if (n.depth != nodes[n.parent].depth + 1) return fmt::format("node {}: depth {} is not parent's + 1", i, n.depth);
      if (n.depth > static_cast<std::uint32_t>(levels)) return fmt::format("node {}: depth {} > levels {}", i, n.depth, levels);
    }
    if (n.num_children > static_cast<std::uint32_t>(k)) return fmt::format("node {}: {} children > k = {}", i, n.num_children, k);
    if (n.num_children > 0) {
      if (n.first_child <= i || std::uint64_t{n.first_child} + n.num_children > nodes.size())
        return fmt::format("node {}: children [{}, +{}) out of range", i, n.first_child, n.num_children);
      for (std::uint32_t c = 0; c < n.num_children; ++c)
        if (nodes[n.first_child + c].parent != i) return fmt::format("node {}: child {} has another parent", i, n.first_child + c);
      if (n.word != kNoWord) return fmt::format("inner node {} has word {}", i, n.word);
      children_total += n.num_children;
    } else if (i > 0) {
      if (n.word == kNoWord || n.word >= word_nodes.size() || word_nodes[n.word] != i)
        return fmt::format("leaf {}: word id {} not in the word table", i, n.word);
      if (!std::isfinite(n.weight) || n.weight < 0.0) return fmt::format("leaf {}: bad weight {}", i, n.weight);
      ++leaves;
    }
  }
  if (children_total != nodes.size() - 1) return "some nodes are not children of their parent";
  if (leaves != word_nodes.size()) return fmt::format("{} leaves but {} words", leaves, word_nodes.size());
  if (nodes.size() > 1 && nodes[0].num_children == 0) return "root without children";
  return "";
}

Vocabulary::Vocabulary(VocabularyData data) : data_(std::move(data)) {
  if (const std::string e = data_.Check(); !e.empty()) throw DataError("vocabulary: " + e);
}

std::size_t Vocabulary::MemoryBytes() const {
  return data_.nodes.size() * sizeof(VocabularyNode) + data_.centroids.data().size() * sizeof(std::uint64_t) +
         data_.word_nodes.size() * sizeof(NodeId);
}

WordId Vocabulary::Quantize(const std::uint64_t* d, int levels_up, NodeId* node_at_level) const {
  const int words = data_.centroids.words();
  const std::uint32_t target = static_cast<std::uint32_t>(std::max(1, data_.levels - levels_up));
  NodeId id = 0;
  NodeId at_level = 0;
  bool have_level = false;
  while (data_.nodes[id].num_children > 0) {
    const VocabularyNode& n = data_.nodes[id];
    NodeId best = n.first_child;
    int best_d = HammingDistance(d, data_.centroids[best], words);
    for (std::uint32_t c = 1; c < n.num_children; ++c) {
      const int dist = HammingDistance(d, data_.centroids[n.first_child + c], words);
      if (dist < best_d) {
        best_d = dist;
        best = n.first_child + c;
      }
    }
    id = best;
    if (!have_level && data_.nodes[id].depth == target) {
      at_level = id;
      have_level = true;
    }
  }
  if (node_at_level) *node_at_level = have_level ? at_level : id;
  return data_.nodes[id].word;
}

void Vocabulary::Transform(const DescriptorSet& descriptors, BowVector* bow, FeatureVector* fv, int levels_up) const {
  if (bow) bow->clear();
  if (fv) fv->clear();
  if (descriptors.empty() || empty()) return;
  if (descriptors.bits() != descriptor_bits())
    throw DataError(fmt::format("vocabulary: {}-bit descriptors given to a {}-bit vocabulary", descriptors.bits(),
                                descriptor_bits()));
  std::map<WordId, std::uint32_t> counts;
  for (std::size_t i = 0; i < descriptors.size(); ++i) {
    NodeId node = 0;
    const WordId w = Quantize(descriptors[i], levels_up, &node);
    ++counts[w];
    if (fv) (*fv)[node].push_back(static_cast<std::uint32_t>(i));
  }
  if (!bow) return;
  // tf-idf (paper eq. 1): (n_iw / n_i) * log(N / N_i); the 1/n_i cancels in the L1 normalization.
  double sum = 0.0;
  for (const auto& [w, c] : counts) {
    const double v = c * WordWeight(w);
    if (v > 0.0) {
      (*bow)[w] = v;
      sum += v;
    }
  }
  if (sum > 0.0)
    for (auto& [w, v] : *bow) v /= sum;
}

namespace {

// Nearest centroid (ties -> lower index) of every member, optionally over several threads.
void Assign(const DescriptorSet& all, const std::vector<std::uint32_t>& members, const DescriptorSet& centers,
            int threads, std::vector<std::uint32_t>* assignment) {
  assignment->resize(members.size());
  const int words = all.words();
  auto work = [&](std::size_t begin, std::size_t end) {
    for (std::size_t m = begin; m < end; ++m) {
      const std::uint64_t* d = all[members[m]];
      std::uint32_t best = 0;
      int best_d = HammingDistance(d, centers[0], words);
      for (std::size_t c = 1; c < centers.size(); ++c) {
        const int dist = HammingDistance(d, centers[c], words);
        if (dist < best_d) {
          best_d = dist;
          best = static_cast<std::uint32_t>(c);
        }
      }
      (*assignment)[m] = best;
    }
  };
  const std::size_t n = members.size();
  if (threads <= 1 || n < 8192) {  // below this, starting threads costs more than it saves
    work(0, n);
    return;
  }
  std::vector<std::thread> pool;
  const std::size_t chunk = (n + threads - 1) / threads;
  for (int t = 0; t < threads; ++t) {
    const std::size_t b = std::min(n, t * chunk), e = std::min(n, b + chunk);
    if (b < e) pool.emplace_back(work, b, e);
  }
  for (auto& th : pool) th.join();
}

struct Cluster {
  std::vector<std::uint64_t> centroid;
  std::vector<std::uint32_t> members;
};

// Splits `members` into at most k clusters. <= k members: one cluster per distinct descriptor.
// Otherwise k-medians++ seeding (Arthur & Vassilvitskii 2007 with D^2 sampling) and k-majority
// iterations; the final clusters are the nearest-centroid assignment to the final centroids, so
// that a greedy descent of the tree reproduces the training assignment.
std::vector<Cluster> Split(const DescriptorSet& all, const std::vector<std::uint32_t>& members, const VocabularyOptions& o,
                           std::mt19937& rng) {
  const int words = all.words();
  std::vector<Cluster> out;
  if (members.size() <= static_cast<std::size_t>(o.k)) {
    for (std::uint32_t m : members) {
      bool found = false;
      for (Cluster& c : out)
        if (HammingDistance(c.centroid.data(), all[m], words) == 0) {
          c.members.push_back(m);
          found = true;
          break;
        }
      if (!found) out.push_back({std::vector<std::uint64_t>(all[m], all[m] + words), {m}});
    }
    return out;
  }
  // Seeding.
  DescriptorSet centers(all.bits());
  std::vector<double> d2(members.size(), std::numeric_limits<double>::max());
  std::uniform_int_distribution<std::size_t> first(0, members.size() - 1);
  std::size_t pick = first(rng);
  while (true) {
    centers.Append(all[members[pick]]);
    if (centers.size() == static_cast<std::size_t>(o.k)) break;
    double total = 0.0;
    const std::uint64_t* c = centers[centers.size() - 1];
    for (std::size_t m = 0; m < members.size(); ++m) {
      const double d = HammingDistance(all[members[m]], c, words);
      d2[m] = std::min(d2[m], d * d);
      total += d2[m];
    }
    if (total <= 0.0) break;  // every member equals a center already
    std::uniform_real_distribution<double> u(0.0, total);
    const double r = u(rng);
    double acc = 0.0;
    pick = members.size() - 1;
    for (std::size_t m = 0; m < members.size(); ++m) {
      acc += d2[m];
      if (acc >= r && d2[m] > 0.0) {
        pick = m;
        break;
      }
    }
    if (d2[pick] <= 0.0) break;
  }
  // k-majority iterations.
  std::vector<std::uint32_t> assignment, previous;
  std::vector<std::vector<std::uint32_t>> groups;
  for (int it = 0; it < o.max_iterations; ++it) {
    Assign(all, members, centers, o.threads, &assignment);
    if (assignment == previous) break;
    previous = assignment;
    groups.assign(centers.size(), {});
    for (std::size_t m = 0; m < members.size(); ++m) groups[assignment[m]].push_back(members[m]);
    for (std::size_t c = 0; c < centers.size(); ++c)
      if (!groups[c].empty()) BitwiseMajority(all, groups[c], centers[c]);  // empty: keep the old center
    if (it + 1 == o.max_iterations) Assign(all, members, centers, o.threads, &assignment);
  }
  groups.assign(centers.size(), {});
  for (std::size_t m = 0; m < members.size(); ++m) groups[assignment[m]].push_back(members[m]);
  for (std::size_t c = 0; c < centers.size(); ++c)
    if (!groups[c].empty())
      out.push_back({std::vector<std::uint64_t>(centers[c], centers[c] + words), std::move(groups[c])});
  return out;
}

struct Builder {
  const DescriptorSet& all;
  const VocabularyOptions& o;
  std::mt19937 rng;
  VocabularyData* data;
  std::vector<NodeId>* leaf_of;  // per descriptor

  void Build(NodeId node, const std::vector<std::uint32_t>& members) {
    std::vector<Cluster> clusters = Split(all, members, o, rng);
    const NodeId first = static_cast<NodeId>(data->nodes.size());
    data->nodes[node].first_child = first;
    data->nodes[node].num_children = static_cast<std::uint32_t>(clusters.size());
    const std::uint32_t depth = data->nodes[node].depth + 1;
    for (const Cluster& c : clusters) {
      VocabularyNode n;
      n.parent = node;
      n.depth = depth;
      data->nodes.push_back(n);
      data->centroids.Append(c.centroid.data());
    }
    for (std::size_t i = 0; i < clusters.size(); ++i) {
      const NodeId child = first + static_cast<NodeId>(i);
      if (depth < static_cast<std::uint32_t>(o.levels) && clusters[i].members.size() > 1 && clusters.size() > 1) {
        Build(child, clusters[i].members);
      } else {
        for (std::uint32_t m : clusters[i].members) (*leaf_of)[m] = child;
      }
    }
  }
};

}  // namespace

Vocabulary Vocabulary::Train(const std::vector<DescriptorSet>& documents, const VocabularyOptions& options,
                             std::vector<WordId>* leaf_of_descriptor) {
  if (const std::string e = options.Check(); !e.empty()) throw ConfigError("vocabulary options: " + e);
  DescriptorSet all;
  std::vector<std::uint32_t> doc_of;
  for (std::size_t d = 0; d < documents.size(); ++d) {
    all.Append(documents[d]);  // DataError for mixed sizes
    doc_of.insert(doc_of.end(), documents[d].size(), static_cast<std::uint32_t>(d));
  }
  if (all.empty()) throw DataError("vocabulary: no training descriptors");
  if (all.size() >= std::numeric_limits<std::uint32_t>::max()) throw DataError("vocabulary: too many descriptors");

  VocabularyData data;
  data.k = options.k;
  data.levels = options.levels;
  data.descriptor_name = options.descriptor_name;
  data.training_images = documents.size();
  data.training_descriptors = all.size();
  data.centroids = DescriptorSet(all.bits(), 1);
  data.nodes.push_back(VocabularyNode{});
  std::vector<NodeId> leaf_node(all.size(), 0);
  std::vector<std::uint32_t> members(all.size());
  for (std::size_t i = 0; i < members.size(); ++i) members[i] = static_cast<std::uint32_t>(i);
  Builder b{all, options, std::mt19937(options.seed), &data, &leaf_node};
  b.Build(0, members);

  // Words in node-id order.
  for (NodeId id = 1; id < data.nodes.size(); ++id)
    if (data.nodes[id].num_children == 0) {
      data.nodes[id].word = static_cast<WordId>(data.word_nodes.size());
      data.word_nodes.push_back(id);
    }
  // idf_i = log(N / N_i), N_i = number of training documents containing word i.
  std::vector<std::uint32_t> docs_with(data.word_nodes.size(), 0);
  std::vector<std::uint32_t> last_doc(data.word_nodes.size(), std::numeric_limits<std::uint32_t>::max());
  for (std::size_t i = 0; i < all.size(); ++i) {
    const WordId w = data.nodes[leaf_node[i]].word;
    if (last_doc[w] != doc_of[i]) {
      last_doc[w] = doc_of[i];
      ++docs_with[w];
    }
  }
  const double n_docs = static_cast<double>(documents.size());
  for (WordId w = 0; w < data.word_nodes.size(); ++w)
    data.nodes[data.word_nodes[w]].weight = std::log(n_docs / static_cast<double>(docs_with[w]));
  if (leaf_of_descriptor) {
    leaf_of_descriptor->resize(all.size());
    for (std::size_t i = 0; i < all.size(); ++i) (*leaf_of_descriptor)[i] = data.nodes[leaf_node[i]].word;
  }
  return Vocabulary(std::move(data));
}

}  // namespace dkvins::loop
