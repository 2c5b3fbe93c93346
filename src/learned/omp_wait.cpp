#include "learned/omp_wait.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace dkvins::learned {
namespace {

// Under valgrind /proc/self/exe is valgrind's tool binary, which refuses to start on its own (and a
// restarted program would leave valgrind): its preload library in LD_PRELOAD marks such a run.
bool UnderValgrind() {
  const char* preload = std::getenv("LD_PRELOAD");
  return preload != nullptr && std::strstr(preload, "vgpreload") != nullptr;
}

}  // namespace

void RestartWithPassiveOmpWait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || argv == nullptr || argv[0] == nullptr) return;
  if (UnderValgrind()) return;
  if (::setenv("OMP_WAIT_POLICY", "PASSIVE", 0) != 0) return;
  ::execv("/proc/self/exe", argv);  // returns only on failure: run on with the default policy
}

}  // namespace dkvins::learned
