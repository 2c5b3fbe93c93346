#include "loop/bow_database.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "core/error.h"
#include "loop/vocabulary_io.h"

namespace dkvins::loop {
namespace {

constexpr char kDbMagic[8] = {'D', 'K', 'B', 'O', 'W', 'D', 'B', '\1'};
constexpr std::uint32_t kDbVersion = 1;

BowVector Normalized(const BowVector& v) {
  double s = 0.0;
  for (const auto& [w, x] : v) s += std::abs(x);
  BowVector out;
  if (s <= 0.0) return out;
  for (const auto& [w, x] : v)
    if (x != 0.0) out.emplace_hint(out.end(), w, std::abs(x) / s);
  return out;
}

template <typename T>
void Put(std::string* s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // host order; x86/ARM little-endian
  s->append(b, sizeof(T));
}

// Bounds-checked reader over the payload.
struct Reader {
  const std::string& bytes;
  std::size_t pos = 0;
  const std::string& what;
  template <typename T>
  T Get() {
    if (bytes.size() - pos < sizeof(T)) throw DataError(what + ": truncated keyframe database payload");
    T v;
    std::memcpy(&v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  // A count whose items need at least `min_item_bytes` each: reject counts the data cannot hold.
  std::uint32_t Count(std::size_t min_item_bytes, const char* of) {
    const std::uint32_t n = Get<std::uint32_t>();
    if (static_cast<std::uint64_t>(n) * min_item_bytes > bytes.size() - pos)
      throw DataError(fmt::format("{}: absurd {} count {} at byte {}", what, of, n, pos));
    return n;
  }
};

}  // namespace

void BowDatabase::Add(EntryId entry, const BowVector& bow, const FeatureVector& fv) {
  if (index_of_.count(entry)) throw DataError(fmt::format("keyframe database: entry {} added twice", entry));
  const std::uint32_t index = static_cast<std::uint32_t>(entries_.size());
  entries_.push_back({entry, Normalized(bow), fv});
  index_of_[entry] = index;
  for (const auto& [w, x] : entries_.back().bow) inverse_[w].push_back({index, x});
}

std::vector<QueryResult> BowDatabase::Query(const BowVector& bow, int max_results, EntryId max_entry_id_exclusive,
                                            double min_score) const {
  std::vector<QueryResult> out;
  const BowVector q = Normalized(bow);
  if (q.empty() || entries_.empty()) return out;
  // Inverse-file form of the L1 score for L1-normalized vectors (Galvez-Lopez & Tardos 2012):
  // s = 1 - 0.5 * sum_i |q_i - e_i| = 0.5 * sum_{i in q and e} (q_i + e_i - |q_i - e_i|).
  std::vector<double> acc(entries_.size(), 0.0);
  std::vector<std::uint32_t> touched;
  for (const auto& [w, qi] : q) {
    const auto it = inverse_.find(w);
    if (it == inverse_.end()) continue;
    for (const Posting& p : it->second) {
      if (entries_[p.index].id >= max_entry_id_exclusive) continue;
      if (acc[p.index] == 0.0) touched.push_back(p.index);
      acc[p.index] += qi + p.weight - std::abs(qi - p.weight);
    }
  }
  out.reserve(touched.size());
  for (std::uint32_t i : touched) {
    const double s = std::min(1.0, 0.5 * acc[i]);
    if (s > 0.0 && s >= min_score) out.push_back({entries_[i].id, s});
  }
  auto better = [](const QueryResult& a, const QueryResult& b) {
    return a.score > b.score || (a.score == b.score && a.entry < b.entry);
  };
  if (max_results > 0 && out.size() > static_cast<std::size_t>(max_results)) {
    std::partial_sort(out.begin(), out.begin() + max_results, out.end(), better);
    out.resize(static_cast<std::size_t>(max_results));
  } else {
    std::sort(out.begin(), out.end(), better);
  }
  return out;
}

const BowVector& BowDatabase::Bow(EntryId entry) const {
  const auto it = index_of_.find(entry);
  if (it == index_of_.end()) throw DataError(fmt::format("keyframe database: no entry {}", entry));
  return entries_[it->second].bow;
}

const FeatureVector& BowDatabase::Features(EntryId entry) const {
  const auto it = index_of_.find(entry);
  if (it == index_of_.end()) throw DataError(fmt::format("keyframe database: no entry {}", entry));
  return entries_[it->second].fv;
}

std::vector<EntryId> BowDatabase::Entries() const {
  std::vector<EntryId> ids;
  ids.reserve(entries_.size());
  for (const Entry& e : entries_) ids.push_back(e.id);
  return ids;
}

void BowDatabase::Clear() {
  entries_.clear();
  index_of_.clear();
  inverse_.clear();
}

void BowDatabase::Save(std::ostream& out) const {
  std::string payload;
  Put<std::uint64_t>(&payload, entries_.size());
  for (const Entry& e : entries_) {
    Put<std::int64_t>(&payload, e.id);
    Put<std::uint32_t>(&payload, static_cast<std::uint32_t>(e.bow.size()));
    for (const auto& [w, x] : e.bow) {
      Put<std::uint32_t>(&payload, w);
      Put<double>(&payload, x);
    }
    Put<std::uint32_t>(&payload, static_cast<std::uint32_t>(e.fv.size()));
    for (const auto& [node, idx] : e.fv) {
      Put<std::uint32_t>(&payload, node);
      Put<std::uint32_t>(&payload, static_cast<std::uint32_t>(idx.size()));
      for (std::uint32_t i : idx) Put<std::uint32_t>(&payload, i);
    }
  }
  std::string header(kDbMagic, sizeof(kDbMagic));
  Put<std::uint32_t>(&header, kDbVersion);
  Put<std::uint64_t>(&header, payload.size());
  Put<std::uint64_t>(&header, Fnv1a64(payload.data(), payload.size()));
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
  if (!out) throw DataError("keyframe database: write failed");
}

void BowDatabase::Load(std::istream& in, const std::string& what) {
  char header[28];
  in.read(header, sizeof(header));
  if (in.gcount() != static_cast<std::streamsize>(sizeof(header)))
    throw DataError(what + ": truncated keyframe database header");
  if (std::memcmp(header, kDbMagic, sizeof(kDbMagic)) != 0) throw DataError(what + ": bad magic: not a keyframe database");
  std::uint32_t version;
  std::uint64_t size, checksum;
  std::memcpy(&version, header + 8, 4);
  std::memcpy(&size, header + 12, 8);
  std::memcpy(&checksum, header + 20, 8);
  if (version != kDbVersion)
    throw DataError(fmt::format("{}: unsupported keyframe database version {} (reads {})", what, version, kDbVersion));
  // Read in chunks so that an absurd size costs no more memory than the data present.
  std::string payload;
  constexpr std::size_t kChunk = 1 << 20;
  while (payload.size() < size) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, size - payload.size()));
    const std::size_t old = payload.size();
    payload.resize(old + n);
    in.read(payload.data() + old, static_cast<std::streamsize>(n));
    if (in.gcount() != static_cast<std::streamsize>(n))
      throw DataError(fmt::format("{}: truncated keyframe database: {} of {} payload bytes", what,
                                  old + static_cast<std::size_t>(in.gcount()), size));
  }
  if (Fnv1a64(payload.data(), payload.size()) != checksum) throw DataError(what + ": keyframe database checksum mismatch");
  Reader r{payload, 0, what};
  const std::uint64_t n = r.Get<std::uint64_t>();
  if (n > payload.size() / 16) throw DataError(fmt::format("{}: absurd entry count {}", what, n));
  BowDatabase db;
  for (std::uint64_t e = 0; e < n; ++e) {
    const EntryId id = r.Get<std::int64_t>();
    BowVector bow;
    for (std::uint32_t i = 0, nb = r.Count(12, "word"); i < nb; ++i) {
      const WordId w = r.Get<std::uint32_t>();
      const double x = r.Get<double>();
      if (!std::isfinite(x) || x < 0.0) throw DataError(fmt::format("{}: entry {}: bad weight", what, id));
      bow[w] = x;
    }
    FeatureVector fv;
    for (std::uint32_t i = 0, nf = r.Count(8, "node"); i < nf; ++i) {
      const NodeId node = r.Get<std::uint32_t>();
      std::vector<std::uint32_t>& idx = fv[node];
      const std::uint32_t m = r.Count(4, "feature index");
      idx.resize(m);
      for (std::uint32_t j = 0; j < m; ++j) idx[j] = r.Get<std::uint32_t>();
    }
    if (db.Contains(id)) throw DataError(fmt::format("{}: entry {} appears twice", what, id));
    // Stored vectors are already normalized: keep them bit-exact (no re-normalization).
    const std::uint32_t index = static_cast<std::uint32_t>(db.entries_.size());
    db.entries_.push_back({id, std::move(bow), std::move(fv)});
    db.index_of_[id] = index;
    for (const auto& [w, x] : db.entries_.back().bow) db.inverse_[w].push_back({index, x});
  }
  if (r.pos != payload.size()) throw DataError(what + ": trailing bytes in the keyframe database");
  *this = std::move(db);
}

}  // namespace dkvins::loop
