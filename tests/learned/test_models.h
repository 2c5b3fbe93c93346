// Test models for the learned runtime: the tiny analytic TorchScript models written by
// make_test_models.py (generated once per build tree with /usr/bin/python3), and the real
// exported models of the `models` target. Tests skip with a clear message when absent.
#pragma once
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "support/test_paths.h"

namespace dkvins::test {

// Folder with the tiny models, generated when missing or older than the script; empty when
// /usr/bin/python3 with torch is not available.
inline std::filesystem::path TinyModelDir() {
  namespace fs = std::filesystem;
  const fs::path script = SourceDir() / "tests" / "learned" / "make_test_models.py";
  const fs::path dir = BinaryDir() / "test_models";
  const fs::path stamp = dir / "stamp";
  std::error_code ec;
  if (fs::exists(stamp) && fs::last_write_time(stamp, ec) >= fs::last_write_time(script, ec)) return dir;
  if (std::system("/usr/bin/python3 -c 'import torch' >/dev/null 2>&1") != 0) return {};
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + dir.string() + "'";
  if (std::system(cmd.c_str()) != 0 || !fs::exists(stamp)) return {};
  return dir;
}

// Path of a model exported by the `models` target into <build>/models; empty when absent.
inline std::filesystem::path BuiltModel(const std::string& file) {
  const auto p = BinaryDir() / "models" / file;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

// The 8-bit image of make_test_models.py's pattern_image(h, w).
inline cv::Mat PatternImage(int h, int w) {
  cv::Mat m(h, w, CV_8U);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>((x * 37 + y * 91 + x * y * 13) % 251);
  return m;
}

// Reads the reference format of tools/models/reference_outputs.py: int64 count, then per tensor
// int64 ndims, int64 dims, float32 data (little endian). Returns {} on a malformed file.
struct RefTensor {
  std::vector<int64_t> shape;
  std::vector<float> data;
};
inline std::vector<RefTensor> ReadReference(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  int64_t count = 0;
  if (!f.read(reinterpret_cast<char*>(&count), 8) || count < 0 || count > 64) return {};
  std::vector<RefTensor> out(count);
  for (auto& t : out) {
    int64_t nd = 0;
    if (!f.read(reinterpret_cast<char*>(&nd), 8) || nd < 0 || nd > 8) return {};
    t.shape.resize(nd);
    int64_t n = 1;
    for (auto& d : t.shape) {
      if (!f.read(reinterpret_cast<char*>(&d), 8) || d < 0) return {};
      n *= d;
    }
    t.data.resize(n);
    if (n > 0 && !f.read(reinterpret_cast<char*>(t.data.data()), 4 * n)) return {};
  }
  return out;
}

}  // namespace dkvins::test

#define DKVINS_REQUIRE_TINY_MODELS(dir)                                                       \
  const std::filesystem::path dir = ::dkvins::test::TinyModelDir();                           \
  if (dir.empty())                                                                            \
  GTEST_SKIP() << "tiny TorchScript test models unavailable: /usr/bin/python3 with torch is " \
                  "needed to run tests/learned/make_test_models.py"

#define DKVINS_REQUIRE_BUILT_MODEL(var, file)                                                          \
  const std::filesystem::path var = ::dkvins::test::BuiltModel(file);                                  \
  if (var.empty())                                                                                      \
  GTEST_SKIP() << "model '" << (file) << "' not exported in this build tree; run `cmake --build "      \
               << ::dkvins::test::BinaryDir().string() << " --target models` (needs ../shared/models)"
