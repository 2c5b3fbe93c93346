// Map file loader (loop/map_io.h, `dkvins run --load-map`) on arbitrary bytes: a map or a
// DataError, never a crash or a huge allocation. As in fuzz_vocabulary, each input is tried as
// is and then with the header's payload size and FNV-1a checksum fixed up, so that mutations
// reach the keyframe / descriptor / edge parsing behind the checksum.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/error.h"
#include "loop/map_io.h"
#include "loop/vocabulary_io.h"

namespace {
void Load(const std::string& bytes) {
  try {
    const dkvins::loop::MapData m = dkvins::loop::DeserializeMap(bytes, "fuzz.map");
    // What loads must save and load again.
    (void)dkvins::loop::DeserializeMap(dkvins::loop::SerializeMap(m), "fuzz.map (re-saved)");
  } catch (const dkvins::Error&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  Load(bytes);
  // Layout (map_io.cpp): 8 magic, u32 version, u64 payload size, u64 checksum, payload.
  constexpr size_t kHeader = 28, kPayloadSizeAt = 12, kChecksumAt = 20;
  if (bytes.size() >= kHeader) {
    const std::uint64_t payload = bytes.size() - kHeader;
    const std::uint64_t sum = dkvins::loop::Fnv1a64(bytes.data() + kHeader, payload);
    std::memcpy(&bytes[kPayloadSizeAt], &payload, 8);  // little-endian host (x86-64)
    std::memcpy(&bytes[kChecksumAt], &sum, 8);
    Load(bytes);
  }
  return 0;
}
