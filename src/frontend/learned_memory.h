// Where LibTorch's activations live (issue 16, the ALIKED peak). The pipeline executables serve
// every allocation up to 64 MiB from glibc's heap and keep its freed space
// (core/heap_tuning.h: it saves the page faults of the megabyte-sized per-frame buffers). A
// network's forward pass allocates and frees tens of such maps per image (ALIKED-t16 at 752x480:
// 6-24 MB each); out of the heap their freed space stays resident and fragments, so the process
// peaks well above the forward pass's live set. The learned front-ends therefore hand blocks
// from a smaller size on back to mmap, which returns them to the OS on free.
#pragma once
#include <cstddef>

namespace dkvins::frontend {

// Sets glibc's mmap threshold (process-wide; also turns off glibc's own adjustment of it).
// 0 leaves the allocator as it is. Returns false where the C library has no such setting.
bool SetLargeBlockMmapThreshold(std::size_t bytes);

}  // namespace dkvins::frontend
