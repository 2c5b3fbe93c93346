// Expensive, deterministic test inputs (rendered sequences, vocabularies, first runs) built once
// and shared by the test processes of one executable: ctest runs every TEST in its own process,
// in parallel, and re-rendering the same sequence in each of them dominated the suite's time.
//
// The first process that needs a product builds it under a file lock; the others wait and read
// it. Products live in <build>/test_scratch/<cache_name>.<size>-<mtime of this executable>/, so a
// rebuilt binary never reads results of older code; caches of older builds unused for an hour
// are removed.
#pragma once
#include <filesystem>
#include <functional>
#include <string>

namespace dkvins::test {

// Folder of this executable's products, <build>/test_scratch/<cache_name>.<size>-<mtime>.
std::filesystem::path SharedProductRoot(const std::string& cache_name);

// ROOT/name, made by `build(ROOT/name)` unless another process already did (or is doing it:
// then this waits on the lock). A build that throws leaves nothing behind.
std::filesystem::path SharedProduct(const std::string& cache_name, const std::string& name,
                                    const std::function<void(const std::filesystem::path&)>& build);

}  // namespace dkvins::test
