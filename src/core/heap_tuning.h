// Process-wide glibc malloc settings for whole runs. The estimator and the front-end free and
// allocate megabyte-sized buffers every frame (solver systems, image pyramids); with glibc's
// defaults those come from mmap and go back to the OS on free, and each frame faults them in
// again (40 s rendered easy, stereo_imu, threaded: 761 k minor page faults and 4.2 s of system
// time without, 17 k and 0.4 s with). Every executable that runs the pipeline calls this first.
#pragma once

namespace dkvins {

// Serve allocations up to 64 MiB from the heap and keep up to 256 MiB of freed heap.
void KeepFreedMemoryInHeap();

}  // namespace dkvins
