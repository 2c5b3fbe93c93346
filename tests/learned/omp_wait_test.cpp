// RestartWithPassiveOmpWait: a child process with OMP_WAIT_POLICY unset must re-execute this test
// binary with the variable set, so that libgomp starts with the passive policy; the re-executed
// binary records what libgomp reports (the probe below) and exits before any test runs.
#include "learned/omp_wait.h"

#include <dlfcn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace dkvins::learned {
namespace {

// In the re-executed child (DKVINS_OMP_PROBE = output file): the variable as the program found
// it, then libgomp's own report of its settings (omp_display_env writes to stderr), then exit.
const bool kProbed = [] {
  const char* out = std::getenv("DKVINS_OMP_PROBE");
  if (out == nullptr) return false;
  FILE* f = std::fopen(out, "w");
  if (f == nullptr) std::_Exit(4);
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  std::fprintf(f, "policy=%s\n", policy != nullptr ? policy : "(unset)");
  std::fflush(f);
  void* gomp = ::dlopen("libgomp.so.1", RTLD_NOW);  // the copy loaded at start, if any
  auto display = gomp != nullptr ? reinterpret_cast<void (*)(int)>(::dlsym(gomp, "omp_display_env")) : nullptr;
  if (display != nullptr) {
    ::dup2(::fileno(f), STDERR_FILENO);
    display(1);
  }
  std::fclose(f);
  std::_Exit(0);
}();

// Runs RestartWithPassiveOmpWait in a child with OMP_WAIT_POLICY = policy (nullptr: unset);
// returns the child's exit status (3: the call returned) and the probe's output ("" if none).
int RunChild(const char* policy, std::string* probe, const char* ld_preload = nullptr) {
  const std::string out = testing::TempDir() + "dkvins_omp_probe_" + std::to_string(::getpid()) + ".txt";
  std::remove(out.c_str());
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (policy != nullptr) ::setenv("OMP_WAIT_POLICY", policy, 1); else ::unsetenv("OMP_WAIT_POLICY");
    ::unsetenv("GOMP_SPINCOUNT");
    if (ld_preload != nullptr) ::setenv("LD_PRELOAD", ld_preload, 1);
    ::setenv("DKVINS_OMP_PROBE", out.c_str(), 1);
    char name[] = "test_learned";
    char* argv[] = {name, nullptr};
    RestartWithPassiveOmpWait(argv);
    std::_Exit(3);
  }
  int status = -1;
  ::waitpid(pid, &status, 0);
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  *probe = ss.str();
  std::remove(out.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(OmpWait, UnsetPolicyRestartsTheProgramWithLibgompPassive) {
  ASSERT_FALSE(kProbed);
  std::string probe;
  EXPECT_EQ(RunChild(nullptr, &probe), 0) << "the call returned instead of restarting";
  EXPECT_NE(probe.find("policy=PASSIVE\n"), std::string::npos) << probe;
  // libgomp itself started passive: no spinning before a thread sleeps (the default is 300000).
  EXPECT_NE(probe.find("GOMP_SPINCOUNT = '0'"), std::string::npos) << probe;
}

TEST(OmpWait, PolicySetByTheUserIsKeptWithoutARestart) {
  std::string probe;
  EXPECT_EQ(RunChild("ACTIVE", &probe), 3);
  EXPECT_TRUE(probe.empty()) << probe;
}

// Valgrind's preload library in LD_PRELOAD (a missing path here: a restart would warn and run on
// without it, exit status 0): no restart, the call returns.
TEST(OmpWait, NoRestartUnderValgrind) {
  std::string probe;
  EXPECT_EQ(RunChild(nullptr, &probe, "/nonexistent/vgpreload_core-amd64-linux.so"), 3);
  EXPECT_TRUE(probe.empty()) << probe;
}

}  // namespace
}  // namespace dkvins::learned
