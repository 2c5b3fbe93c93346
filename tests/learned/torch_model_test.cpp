// Loading errors of the TorchScript runtime: each names the file and what is wrong.
#include "learned/torch_model.h"

#include <cstdlib>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "core/error.h"
#include "learned/keypoint_model.h"
#include "learned/lightglue_model.h"
#include "learned/test_models.h"

namespace dkvins::learned {
namespace {

std::string LoadError(const std::string& path) {
  try {
    KeypointModel m(path, {});
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TorchModel, MissingFileNamesPathAndHowToProduceIt) {
  const std::string path = (test::ScratchDir() / "no_such_model.pt").string();
  const std::string msg = LoadError(path);
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("--target models"), std::string::npos) << msg;
  EXPECT_NE(msg.find("scripts/fetch_models.sh"), std::string::npos) << msg;
}

TEST(TorchModel, NotTorchScriptIsAClearError) {
  const auto path = test::ScratchDir() / "garbage.pt";
  std::ofstream(path) << "this is not a model\n";
  const std::string msg = LoadError(path.string());
  EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a TorchScript archive"), std::string::npos) << msg;
  // A zip that is not a TorchScript archive gets through the magic check but not torch::jit::load.
  const auto zip = test::ScratchDir() / "fake.pt";
  std::ofstream(zip, std::ios::binary) << "PK\x03\x04 then nothing useful";
  const std::string msg2 = LoadError(zip.string());
  EXPECT_NE(msg2.find("could not be loaded as TorchScript"), std::string::npos) << msg2;
}

TEST(TorchModel, WrongContractNamesBothSignatures) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  const std::string msg = LoadError((dir / "wrong_contract.pt").string());
  EXPECT_NE(msg.find("does not follow the expected contract"), std::string::npos) << msg;
  EXPECT_NE(msg.find("forward(self, Tensor, int, float)"), std::string::npos) << msg;
  // An extractor loaded as a matcher is also refused.
  try {
    LightGlueModel m((dir / "tiny_extractor.pt").string(), {});
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("expected forward(self, Tensor, Tensor"), std::string::npos) << e.what();
  }
}

TEST(TorchModel, CudaWithoutCudaIsAConfigError) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  if (CudaAvailable()) GTEST_SKIP() << "CUDA is available here; the error path cannot be exercised";
  TorchModelOptions o;
  o.device = "cuda";
  try {
    KeypointModel m((dir / "tiny_extractor.pt").string(), o);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("device 'cuda'"), std::string::npos) << e.what();
  }
  o.device = "tpu";
  EXPECT_THROW(KeypointModel((dir / "tiny_extractor.pt").string(), o), ConfigError);
}

TEST(TorchModel, ThreadsAreApplied) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  TorchModelOptions o;
  o.threads = 1;
  KeypointModel m((dir / "tiny_extractor.pt").string(), o);
  EXPECT_EQ(TorchThreads(), 1);
  // The count is per calling thread (OpenMP): a model used from another thread applies it there.
  int in_worker = -1, before = -1;
  std::thread worker([&] {
    before = TorchThreads();
    m.Detect(cv::Mat(64, 64, CV_8UC1, cv::Scalar(128)), 8, 0.0);
    in_worker = TorchThreads();
  });
  worker.join();
  EXPECT_EQ(in_worker, 1) << "a new thread starts with " << before;
}

TEST(TorchModel, ResolveSearchesOptionThenEnvironment) {
  DKVINS_REQUIRE_TINY_MODELS(dir);
  EXPECT_EQ(ResolveModelFile(dir.string(), "tiny_extractor.pt"), (dir / "tiny_extractor.pt").string());
  // An explicit model_dir is authoritative.
  EXPECT_THROW(ResolveModelFile((test::ScratchDir() / "empty").string(), "tiny_extractor.pt"), ConfigError);
  ::setenv("DKVINS_MODEL_DIR", dir.c_str(), 1);
  EXPECT_EQ(ResolveModelFile("", "tiny_extractor.pt"), (dir / "tiny_extractor.pt").string());
  ::unsetenv("DKVINS_MODEL_DIR");
  try {
    ResolveModelFile("", "no_such_model_anywhere.pt");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no_such_model_anywhere.pt"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--target models"), std::string::npos) << msg;
  }
  const auto dirs = ModelSearchDirs("");
  ASSERT_GE(dirs.size(), 2u);
  EXPECT_NE(dirs.back().find("models"), std::string::npos);
}

}  // namespace
}  // namespace dkvins::learned
