// Paths for tests: the repository, the build tree, ../shared, and scratch folders.
#pragma once
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace dkvins::test {

std::filesystem::path SourceDir();
std::filesystem::path BinaryDir();
// ../shared next to the repository (or $DKVINS_SHARED_DIR); empty if absent.
std::filesystem::path SharedDir();
// A fresh, empty folder under the build tree named after the running test.
std::filesystem::path ScratchDir();

}  // namespace dkvins::test

// Skips the current test with a clear message when ../shared/<sub> is missing.
#define DKVINS_REQUIRE_SHARED(sub)                                                   \
  do {                                                                               \
    if (::dkvins::test::SharedDir().empty() ||                                       \
        !std::filesystem::exists(::dkvins::test::SharedDir() / (sub)))               \
      GTEST_SKIP() << "shared data '" << (sub) << "' not found (expected at "        \
                   << (::dkvins::test::SourceDir() / ".." / "shared").string()       \
                   << " or $DKVINS_SHARED_DIR)";                                     \
  } while (0)
