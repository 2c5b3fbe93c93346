// Binary vocabulary loader (loop/vocabulary_io.h) on arbitrary bytes: a vocabulary or a
// DataError, never a crash or a huge allocation (sizes are checked against the input size).
// Each input is tried as is, then with the header's payload size and FNV-1a checksum fixed up,
// so that mutations get past the checksum into the tree validation.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/error.h"
#include "loop/vocabulary_io.h"

namespace {
void Load(const std::string& bytes) {
  try {
    const dkvins::loop::Vocabulary v = dkvins::loop::DeserializeVocabulary(bytes, "fuzz.voc");
    // What loads must save and load again.
    (void)dkvins::loop::DeserializeVocabulary(dkvins::loop::SerializeVocabulary(v), "fuzz.voc (re-saved)");
  } catch (const dkvins::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  Load(bytes);
  constexpr size_t kHeader = 64, kPayloadSizeAt = 40, kChecksumAt = 48;  // see vocabulary_io.h
  if (bytes.size() >= kHeader) {
    const std::uint64_t payload = bytes.size() - kHeader;
    const std::uint64_t sum = dkvins::loop::Fnv1a64(bytes.data() + kHeader, payload);
    std::memcpy(&bytes[kPayloadSizeAt], &payload, 8);  // little-endian host (x86-64)
    std::memcpy(&bytes[kChecksumAt], &sum, 8);
    Load(bytes);
  }
  return 0;
}
