#include "loop/vocabulary_io.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace dkvins::loop {
namespace {

constexpr char kMagic[8] = {'D', 'K', 'V', 'B', 'O', 'W', '\0', '\1'};
constexpr std::size_t kHeaderBytes = 64;
constexpr std::uint32_t kMaxBits = 8192;
constexpr std::uint32_t kMaxK = 1000, kMaxLevels = 20;
constexpr std::uint32_t kMaxNameBytes = 4096;

// Little-endian writers/readers independent of the host.
void PutU32(std::string* s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutU64(std::string* s, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutF64(std::string* s, double d) {
  std::uint64_t v;
  std::memcpy(&v, &d, 8);
  PutU64(s, v);
}
std::uint32_t GetU32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
std::uint64_t GetU64(const char* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}
double GetF64(const char* p) {
  const std::uint64_t v = GetU64(p);
  double d;
  std::memcpy(&d, &v, 8);
  return d;
}

std::size_t NodeRecordBytes(std::uint32_t bits) { return 4 + 4 + 8 + bits / 8; }

}  // namespace

std::uint64_t Fnv1a64(const void* data, std::size_t size, std::uint64_t h) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string SerializeVocabulary(const Vocabulary& voc) {
  const VocabularyData& d = voc.data();
  const std::uint32_t bits = static_cast<std::uint32_t>(d.centroids.bits());
  std::string payload;
  payload.reserve(24 + d.descriptor_name.size() + d.nodes.size() * NodeRecordBytes(bits));
  PutU64(&payload, d.training_images);
  PutU64(&payload, d.training_descriptors);
  PutU32(&payload, static_cast<std::uint32_t>(d.descriptor_name.size()));
  payload += d.descriptor_name;
  const int words = d.centroids.words();
  for (std::size_t i = 0; i < d.nodes.size(); ++i) {
    PutU32(&payload, d.nodes[i].parent);
    PutU32(&payload, d.nodes[i].word);
    PutF64(&payload, d.nodes[i].weight);
    const std::uint64_t* c = d.centroids[i];
    for (int w = 0; w < words; ++w) PutU64(&payload, c[w]);
  }
  std::string out(kMagic, sizeof(kMagic));
  PutU32(&out, kVocabularyFileVersion);
  PutU32(&out, bits);
  PutU32(&out, static_cast<std::uint32_t>(d.k));
  PutU32(&out, static_cast<std::uint32_t>(d.levels));
  PutU64(&out, d.nodes.size());
  PutU64(&out, d.word_nodes.size());
  PutU64(&out, payload.size());
  PutU64(&out, Fnv1a64(payload.data(), payload.size()));
  PutU64(&out, 0);
  out += payload;
  return out;
}

Vocabulary DeserializeVocabulary(const std::string& bytes, const std::string& what) {
  auto fail = [&](const std::string& msg) -> DataError { return DataError(what + ": " + msg); };
  if (bytes.size() < kHeaderBytes)
    throw fail(fmt::format("truncated: {} bytes, a vocabulary header has {}", bytes.size(), kHeaderBytes));
  const char* h = bytes.data();
  if (std::memcmp(h, kMagic, sizeof(kMagic)) != 0) throw fail("bad magic: not a dkvins vocabulary file");
  const std::uint32_t version = GetU32(h + 8);
  if (version != kVocabularyFileVersion)
    throw fail(fmt::format("unsupported version {} (this build reads version {})", version, kVocabularyFileVersion));
  const std::uint32_t bits = GetU32(h + 12), k = GetU32(h + 16), levels = GetU32(h + 20);
  const std::uint64_t num_nodes = GetU64(h + 24), num_words = GetU64(h + 32);
  const std::uint64_t payload_bytes = GetU64(h + 40), checksum = GetU64(h + 48);
  if (bits == 0 || bits % 64 != 0 || bits > kMaxBits)
    throw fail(fmt::format("absurd descriptor bits {} (expected a multiple of 64 up to {})", bits, kMaxBits));
  if (k < 2 || k > kMaxK) throw fail(fmt::format("absurd branching factor k = {}", k));
  if (levels < 1 || levels > kMaxLevels) throw fail(fmt::format("absurd depth L = {}", levels));
  // Sizes are checked against the bytes present before anything is allocated.
  const std::uint64_t available = bytes.size() - kHeaderBytes;
  if (payload_bytes != available)
    throw fail(payload_bytes > available
                   ? fmt::format("truncated: header announces {} payload bytes, {} present", payload_bytes, available)
                   : fmt::format("{} trailing bytes after the payload", available - payload_bytes));
  const std::size_t record = NodeRecordBytes(bits);
  if (num_nodes == 0 || num_nodes > available / record)
    throw fail(fmt::format("absurd node count {} for {} payload bytes", num_nodes, available));
  if (num_words == 0 || num_words >= num_nodes) throw fail(fmt::format("absurd word count {} for {} nodes", num_words, num_nodes));
  const char* p = bytes.data() + kHeaderBytes;
  if (Fnv1a64(p, payload_bytes) != checksum) throw fail("checksum mismatch: the file is corrupt");
  if (payload_bytes < 20) throw fail("truncated payload");
  VocabularyData d;
  d.k = static_cast<int>(k);
  d.levels = static_cast<int>(levels);
  d.training_images = GetU64(p);
  d.training_descriptors = GetU64(p + 8);
  const std::uint32_t name_len = GetU32(p + 16);
  if (name_len > kMaxNameBytes || 20 + name_len + num_nodes * record != payload_bytes)
    throw fail(fmt::format("payload size {} does not match {} nodes of {} bytes and a {}-byte name", payload_bytes,
                           num_nodes, record, name_len));
  d.descriptor_name.assign(p + 20, name_len);
  p += 20 + name_len;
  d.nodes.resize(num_nodes);
  d.centroids = DescriptorSet(static_cast<int>(bits), num_nodes);
  d.word_nodes.assign(num_words, 0);
  const int words = static_cast<int>(bits / 64);
  for (std::uint64_t i = 0; i < num_nodes; ++i, p += record) {
    VocabularyNode& n = d.nodes[i];
    n.parent = GetU32(p);
    n.word = GetU32(p + 4);
    n.weight = GetF64(p + 8);
    std::uint64_t* c = d.centroids[i];
    for (int w = 0; w < words; ++w) c[w] = GetU64(p + 16 + 8 * w);
    if (i == 0) continue;
    if (n.parent >= i) throw fail(fmt::format("node {}: parent {} does not precede it", i, n.parent));
    VocabularyNode& parent = d.nodes[n.parent];
    if (parent.num_children == 0) {
      parent.first_child = static_cast<NodeId>(i);
    } else if (parent.first_child + parent.num_children != i) {
      throw fail(fmt::format("node {}: children of node {} are not consecutive", i, n.parent));
    }
    ++parent.num_children;
    n.depth = parent.depth + 1;
    if (n.word != kNoWord) {
      if (n.word >= num_words) throw fail(fmt::format("node {}: word id {} >= word count {}", i, n.word, num_words));
      d.word_nodes[n.word] = static_cast<NodeId>(i);
    }
  }
  if (const std::string e = d.Check(); !e.empty()) throw fail("inconsistent tree: " + e);
  return Vocabulary(std::move(d));
}

void SaveVocabulary(const Vocabulary& voc, const std::string& path) {
  WriteFileAtomically(path, SerializeVocabulary(voc));
}

Vocabulary LoadVocabulary(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw DataError(path + ": vocabulary file not found");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw DataError(path + ": cannot stat: " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot open the vocabulary");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) throw DataError(path + ": read failed");
  return DeserializeVocabulary(bytes, path);
}

}  // namespace dkvins::loop
