#include "frontend/learned_memory.h"

#include <climits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace dkvins::frontend {

bool SetLargeBlockMmapThreshold(std::size_t bytes) {
  if (bytes == 0) return true;
#if defined(__GLIBC__)
  return bytes <= static_cast<std::size_t>(INT_MAX) && mallopt(M_MMAP_THRESHOLD, static_cast<int>(bytes)) == 1;
#else
  return false;
#endif
}

}  // namespace dkvins::frontend
