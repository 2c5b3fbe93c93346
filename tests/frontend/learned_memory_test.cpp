// The learned front-ends' mmap threshold (learned_memory.h): under the pipeline's heap settings
// (core/heap_tuning.h) a large block comes from the heap; once the threshold is set, blocks from
// it on are mmapped (glibc's mallinfo2().hblkhd counts the bytes in mmapped blocks) and smaller
// ones still come from the heap; MakeLearnedExtractor applies learned.mmap_threshold_kb.
#include "frontend/learned_memory.h"

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "core/heap_tuning.h"
#include "frontend/frontend_options.h"
#include "frontend/tracker_factories.h"
#include "learned/test_models.h"

namespace dkvins::frontend {
namespace {

#if defined(__SANITIZE_ADDRESS__)
#define DKVINS_OWN_ALLOCATOR 1  // AddressSanitizer replaces glibc's malloc (and ignores mallopt)
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DKVINS_OWN_ALLOCATOR 1
#endif
#endif
#define DKVINS_SKIP_UNDER_OWN_ALLOCATOR()
#if defined(DKVINS_OWN_ALLOCATOR)
#undef DKVINS_SKIP_UNDER_OWN_ALLOCATOR
#define DKVINS_SKIP_UNDER_OWN_ALLOCATOR() \
  GTEST_SKIP() << "AddressSanitizer's allocator replaces glibc's: it has no mmap threshold to check"
#endif

#if defined(__GLIBC__)
char* volatile g_sink = nullptr;  // keeps the compiler from eliding malloc / free pairs

// Bytes in mmapped blocks while a block of `bytes` is live, minus those before it.
long MmappedGrowth(std::size_t bytes) {
  const long before = static_cast<long>(mallinfo2().hblkhd);
  char* p = static_cast<char*>(std::malloc(bytes));
  std::memset(p, 1, bytes);
  g_sink = p;
  const long during = static_cast<long>(mallinfo2().hblkhd);
  std::free(g_sink);
  return during - before;
}

constexpr std::size_t kMiB = 1 << 20;

// A block is mmapped only when the heap's free space cannot serve it (glibc's sysmalloc), and
// the pipeline's settings keep freed heap space: each check asks for more than was freed before.
TEST(LearnedMemory, BlocksFromTheThresholdOnAreMmappedUnderThePipelineHeapSettings) {
  DKVINS_SKIP_UNDER_OWN_ALLOCATOR();
  KeepFreedMemoryInHeap();  // what dkvins and its benchmarks run under
  EXPECT_EQ(MmappedGrowth(8 * kMiB), 0) << "the pipeline's settings serve 8 MiB from the heap";
  ASSERT_TRUE(SetLargeBlockMmapThreshold(4 * kMiB));
  EXPECT_GE(MmappedGrowth(24 * kMiB), static_cast<long>(24 * kMiB));
  // Freeing an mmapped block does not raise the threshold to its size (glibc's adjustment is off).
  EXPECT_GE(MmappedGrowth(20 * kMiB), static_cast<long>(20 * kMiB));
  EXPECT_EQ(MmappedGrowth(1 * kMiB), 0) << "smaller blocks stay in the heap";
  EXPECT_TRUE(SetLargeBlockMmapThreshold(0));  // 0: nothing changes
  EXPECT_GE(MmappedGrowth(28 * kMiB), static_cast<long>(28 * kMiB));
  KeepFreedMemoryInHeap();
}

TEST(LearnedMemory, MakeLearnedExtractorAppliesTheConfiguredThreshold) {
  DKVINS_SKIP_UNDER_OWN_ALLOCATOR();
  DKVINS_REQUIRE_BUILT_MODEL(path, "xfeat.pt");
  FrontendOptions o;
  o.tracker = "xfeat";
  o.learned.model_dir = path.parent_path().string();
  KeepFreedMemoryInHeap();
  o.learned.mmap_threshold_kb = 0;
  auto a = MakeLearnedExtractor(o);
  EXPECT_EQ(MmappedGrowth(16 * kMiB), 0) << "mmap_threshold_kb 0 leaves the heap settings";
  o.learned.mmap_threshold_kb = 2048;
  auto b = MakeLearnedExtractor(o);
  EXPECT_GE(MmappedGrowth(32 * kMiB), static_cast<long>(32 * kMiB));
  EXPECT_EQ(MmappedGrowth(1 * kMiB), 0);
  KeepFreedMemoryInHeap();
}
#endif

TEST(LearnedMemory, ThresholdOptionIsValidated) {
  LearnedOptions l;
  EXPECT_EQ(l.mmap_threshold_kb, 8192);
  l.mmap_threshold_kb = -1;
  EXPECT_NE(l.Check().find("mmap_threshold_kb"), std::string::npos);
  l.mmap_threshold_kb = 0;
  EXPECT_EQ(l.Check(), "");
}

}  // namespace
}  // namespace dkvins::frontend
