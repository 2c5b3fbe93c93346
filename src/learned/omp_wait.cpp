#include "learned/omp_wait.h"

#include <unistd.h>

#include <cstdlib>

namespace dkvins::learned {

void RestartWithPassiveOmpWait(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr || argv == nullptr || argv[0] == nullptr) return;
  if (::setenv("OMP_WAIT_POLICY", "PASSIVE", 0) != 0) return;
  ::execv("/proc/self/exe", argv);  // returns only on failure: run on with the default policy
}

}  // namespace dkvins::learned
