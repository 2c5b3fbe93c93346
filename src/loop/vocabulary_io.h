// Binary vocabulary file (little-endian):
//   header (64 bytes): magic "DKVBOW\0\1" | u32 version | u32 descriptor bits | u32 k |
//     u32 levels | u64 node count | u64 word count | u64 payload bytes | u64 FNV-1a-64 of the
//     payload | u64 reserved (0)
//   payload: u64 training images | u64 training descriptors | u32 name length | name bytes |
//     per node: u32 parent | u32 word (0xffffffff = inner node) | f64 weight | bits/8 bytes centroid
// Nodes are stored in id order; children of a node are consecutive, so the tree is rebuilt
// from the parents. Load errors throw DataError "<file>: <what is wrong>".
#pragma once
#include <cstdint>
#include <string>

#include "loop/vocabulary.h"

namespace dkvins::loop {

inline constexpr std::uint32_t kVocabularyFileVersion = 1;

// FNV-1a 64-bit hash of bytes (chained through `h`).
std::uint64_t Fnv1a64(const void* data, std::size_t size, std::uint64_t h = 0xcbf29ce484222325ull);

// Writes atomically (temporary file + rename). DataError when the file cannot be written.
void SaveVocabulary(const Vocabulary& voc, const std::string& path);
// DataError naming the file for: missing/unreadable, truncated, bad magic, wrong version,
// absurd sizes (checked against the file size before allocating), bad checksum, bad tree.
Vocabulary LoadVocabulary(const std::string& path);

// In-memory forms of the same format (used by the tests and the map file); `what` names the
// source in error messages.
std::string SerializeVocabulary(const Vocabulary& voc);
Vocabulary DeserializeVocabulary(const std::string& bytes, const std::string& what);

}  // namespace dkvins::loop
