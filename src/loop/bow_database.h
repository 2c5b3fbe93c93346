// Keyframe database for place recognition (Galvez-Lopez & Tardos 2012, sec. IV-V): an inverse
// index word -> (entry, weight) to score a query against all entries at once, and a direct
// index entry -> FeatureVector for fast descriptor matching of a candidate.
#pragma once
#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <unordered_map>
#include <vector>

#include "loop/vocabulary.h"

namespace dkvins::loop {

using EntryId = std::int64_t;  // e.g. the keyframe id

struct QueryResult {
  EntryId entry = 0;
  double score = 0.0;  // L1 score in [0, 1]
};

class BowDatabase {
 public:
  // Adds an entry; DataError if `entry` is already present.
  void Add(EntryId entry, const BowVector& bow, const FeatureVector& fv = {});
  // Entries with id < max_entry_id_exclusive (to leave out recent keyframes) and score >=
  // min_score, best first (ties -> lower id), at most max_results (<= 0: all).
  std::vector<QueryResult> Query(const BowVector& bow, int max_results,
                                 EntryId max_entry_id_exclusive = INT64_MAX, double min_score = 0.0) const;

  std::size_t Size() const { return entries_.size(); }
  bool Contains(EntryId entry) const { return index_of_.count(entry) > 0; }
  // Position of `entry` in insertion order (-1: absent), and the entry at a position (< Size()):
  // neighbours in the database, whatever the ids between them.
  std::int64_t InsertionIndex(EntryId entry) const {
    const auto it = index_of_.find(entry);
    return it == index_of_.end() ? -1 : static_cast<std::int64_t>(it->second);
  }
  EntryId EntryAt(std::size_t index) const { return entries_.at(index).id; }
  // DataError for an unknown entry.
  const BowVector& Bow(EntryId entry) const;
  const FeatureVector& Features(EntryId entry) const;
  std::vector<EntryId> Entries() const;  // in insertion order
  void Clear();

  // Binary stream form: "DKBOWDB\1" | u32 version | u64 payload bytes | u64 FNV-1a-64 |
  // payload (entries in insertion order with their bow and fv). Load replaces the content;
  // DataError "<what>: ..." for truncated / corrupt data.
  void Save(std::ostream& out) const;
  void Load(std::istream& in, const std::string& what);

 private:
  struct Entry {
    EntryId id = 0;
    BowVector bow;
    FeatureVector fv;
  };
  struct Posting {
    std::uint32_t index;  // into entries_
    double weight;
  };
  std::vector<Entry> entries_;
  std::unordered_map<EntryId, std::uint32_t> index_of_;
  std::unordered_map<WordId, std::vector<Posting>> inverse_;
};

}  // namespace dkvins::loop
