// A scratch folder shared by the tests of one suite. ctest runs every test in its own process,
// two at a time, so a suite-wide fixture (a rendered sequence, a bag) is made by whichever
// process comes first, under an exclusive lock, and reused by the others; it is remade when the
// test executable changed since (a marker records the executable's modification time).
#pragma once
#include <filesystem>
#include <functional>
#include <string>

namespace dkvins::test {

// <build>/test_scratch/<name>/, with `make(dir)` run once into it.
std::filesystem::path SuiteScratchDir(const std::string& name, const std::function<void(const std::filesystem::path&)>& make);

}  // namespace dkvins::test
