#include "core/stop_token.h"

#include <signal.h>
#include <unistd.h>

#include <cstring>

namespace dkvins {

void StopToken::RequestStop(int signal) noexcept {
  int expected = kNone;
  state_.compare_exchange_strong(expected, signal, std::memory_order_acq_rel);
}

StopToken& ProcessStopToken() {
  static StopToken token;
  return token;
}

namespace {

// Only async-signal-safe work here: atomics and _exit.
void OnStopSignal(int sig) {
  StopToken& token = ProcessStopToken();
  if (token.stop_requested()) _exit(ExitStatusForSignal(sig));  // second signal: leave now
  token.RequestStop(sig);
}

}  // namespace

void InstallStopSignalHandlers() {
  (void)ProcessStopToken();  // construct the static before a handler can run
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // reads and writes in flight carry on; the job polls the token
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

std::string SignalName(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
    case SIGKILL: return "SIGKILL";
    default: return "signal " + std::to_string(signal);
  }
}

}  // namespace dkvins
