// Binary vocabulary loader (loop/vocabulary_io.h) on arbitrary bytes: a vocabulary or a
// DataError, never a crash or a huge allocation (sizes are checked against the input size).
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.h"
#include "loop/vocabulary_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const dkvins::loop::Vocabulary v = dkvins::loop::DeserializeVocabulary(bytes, "fuzz.voc");
    // What loads must save to the same bytes' meaning: reload the re-serialized form.
    (void)dkvins::loop::DeserializeVocabulary(dkvins::loop::SerializeVocabulary(v), "fuzz.voc (re-saved)");
  } catch (const dkvins::Error&) {
  }
  return 0;
}
