// Where loop closure finds its vocabulary: next to the executable (default), an absolute path, or
// a path relative to the config file (then the executable); never the working directory. A
// missing configured vocabulary falls back to the default with ORB keyframe descriptors.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/config.h"
#include "loop/loop_closer.h"
#include "loop/loop_options.h"
#include "support/test_paths.h"

namespace dkvins::loop {
namespace {
namespace fs = std::filesystem;

// Restores the working directory at the end of a test.
struct CwdGuard {
  fs::path old = fs::current_path();
  ~CwdGuard() { fs::current_path(old); }
};

LoopOptions LoadFrom(const fs::path& yaml_file, const std::string& text) {
  std::ofstream(yaml_file) << text;
  LoopOptions o;
  o.Load(ConfigNode::LoadFile(yaml_file.string()).Child("loop"));
  return o;
}

TEST(VocabularyPath, RelativePathIsLookedUpNextToTheConfigNotTheWorkingDirectory) {
  const fs::path dir = test::ScratchDir();
  fs::create_directories(dir / "cfg/voc");
  fs::create_directories(dir / "cwd/voc");
  std::ofstream(dir / "cwd/voc/only_in_cwd.bin") << "x";
  std::ofstream(dir / "cfg/voc/next_to_config.bin") << "x";
  CwdGuard guard;
  fs::current_path(dir / "cwd");
  const LoopOptions a = LoadFrom(dir / "cfg/a.yaml", "loop:\n  enabled: true\n  vocabulary: voc/next_to_config.bin\n");
  EXPECT_EQ(a.config_dir, (dir / "cfg").string());
  EXPECT_EQ(fs::path(FindVocabulary(a.vocabulary, a.config_dir)), fs::weakly_canonical(dir / "cfg/voc/next_to_config.bin"));
  const LoopOptions b = LoadFrom(dir / "cfg/b.yaml", "loop:\n  enabled: true\n  vocabulary: voc/only_in_cwd.bin\n");
  EXPECT_EQ(FindVocabulary(b.vocabulary, b.config_dir), "") << "must not be found in the working directory";
  EXPECT_NE(VocabularySearchPlaces(b.vocabulary, b.config_dir).find((dir / "cfg/voc/only_in_cwd.bin").string()),
            std::string::npos);
  // Absolute paths are used as they are.
  EXPECT_EQ(FindVocabulary((dir / "cwd/voc/only_in_cwd.bin").string(), ""),
            fs::weakly_canonical(dir / "cwd/voc/only_in_cwd.bin").string());
}

TEST(VocabularyPath, DefaultIsFoundRelativeToTheExecutable) {
  // The build makes <build>/vocab/orb_default.bin; test executables are in <build>/tests/loop.
  const std::string found = FindVocabulary("");
  ASSERT_FALSE(found.empty()) << "the build makes vocab/orb_default.bin (target vocab_default)";
  EXPECT_EQ(fs::path(found).filename(), "orb_default.bin");
  CwdGuard guard;
  fs::current_path("/");
  EXPECT_EQ(FindVocabulary(""), found) << "the working directory does not matter";
}

TEST(VocabularyPath, MissingConfiguredVocabularyFallsBackToTheDefaultWithOrbDescriptors) {
  if (FindVocabulary("").empty()) GTEST_SKIP() << "no default vocabulary built";
  LoopOptions o;
  o.enabled = true;
  o.vocabulary = "vocab/not_built_anywhere.bin";
  o.config_dir = test::ScratchDir().string();
  const auto voc = LoadLoopVocabulary(&o);
  ASSERT_NE(voc, nullptr);
  EXPECT_EQ(o.descriptor, "orb");
  EXPECT_EQ(o.vocabulary, "");
  EXPECT_EQ(voc->descriptor_bits(), 256);
}

TEST(VocabularyPath, DescriptorOptionIsChecked) {
  const fs::path dir = test::ScratchDir();
  EXPECT_EQ(LoadFrom(dir / "ok.yaml", "loop:\n  descriptor: orb\n").descriptor, "orb");
  EXPECT_EQ(LoopOptions().descriptor, "frontend");
  try {
    LoadFrom(dir / "bad.yaml", "loop:\n  descriptor: sift\n");
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("loop.descriptor must be frontend or orb, got 'sift'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dkvins::loop
