#include "core/heap_tuning.h"

#include <malloc.h>

namespace dkvins {

void KeepFreedMemoryInHeap() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

}  // namespace dkvins
