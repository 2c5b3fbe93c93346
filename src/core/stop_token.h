// Asking a long job (a VIO run, a simulation, a vocabulary build) to stop early and cleanly.
//
// A StopToken is a lock-free flag that any thread, or a signal handler, may set; the job polls
// it between units of work (frames, images) and then finishes as if its input had ended.
// InstallStopSignalHandlers() routes SIGINT and SIGTERM to ProcessStopToken(): the handler only
// stores the signal number in an atomic (async-signal-safe, no logging, no allocation). A second
// SIGINT/SIGTERM ends the process at once with _exit(128 + signal): files written through
// NAME.tmp + rename are then never half-written under their final name (a NAME.tmp may be left).
#pragma once
#include <atomic>
#include <string>

namespace dkvins {

class StopToken {
 public:
  // Asks to stop; `signal` is the signal number, 0 for a stop that is not a signal.
  // Lock-free, so callable from a signal handler. The first request wins.
  void RequestStop(int signal = 0) noexcept;
  bool stop_requested() const noexcept { return state_.load(std::memory_order_acquire) != kNone; }
  // The signal that asked to stop, 0 when none did.
  int signal() const noexcept {
    const int s = state_.load(std::memory_order_acquire);
    return s > 0 ? s : 0;
  }
  void Reset() noexcept { state_.store(kNone, std::memory_order_release); }

 private:
  static constexpr int kNone = -1;  // 0: stop without a signal, > 0: signal number
  std::atomic<int> state_{kNone};
  static_assert(std::atomic<int>::is_always_lock_free, "signal handlers need a lock-free flag");
};

// The token SIGINT / SIGTERM set once InstallStopSignalHandlers() ran.
StopToken& ProcessStopToken();
// Installs the SIGINT / SIGTERM handlers (idempotent).
void InstallStopSignalHandlers();
// "SIGINT", "SIGTERM", ... ("signal N" for others).
std::string SignalName(int signal);
// Shell convention: a job stopped by signal N exits with 128 + N (SIGINT 130, SIGTERM 143).
inline int ExitStatusForSignal(int signal) { return 128 + signal; }

}  // namespace dkvins
