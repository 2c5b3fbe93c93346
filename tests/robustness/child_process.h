// Runs the `dkvins` CLI as a child process the test can signal: spawn, wait until it catches a
// signal (its handler is installed), poll a condition while it runs, send a signal, reap it.
#pragma once
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/test_paths.h"

namespace dkvins::robustness {

class DkvinsChild {
 public:
  // Starts `<build>/dkvins args...`; stdout/stderr go to log_dir/{stdout,stderr}.txt.
  DkvinsChild(const std::vector<std::string>& args, const std::filesystem::path& log_dir) : log_dir_(log_dir) {
    std::filesystem::create_directories(log_dir);
    const std::string bin = (test::BinaryDir() / "dkvins").string();
    const std::string out = (log_dir / "stdout.txt").string(), err = (log_dir / "stderr.txt").string();
    std::vector<std::string> all = {bin};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {  // child: only async-signal-safe calls until exec
      const int o = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (o < 0 || e < 0 || dup2(o, 1) < 0 || dup2(e, 2) < 0) _exit(120);
      execv(bin.c_str(), argv.data());
      _exit(121);
    }
  }
  ~DkvinsChild() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      int st = 0;
      waitpid(pid_, &st, 0);
    }
  }
  DkvinsChild(const DkvinsChild&) = delete;
  DkvinsChild& operator=(const DkvinsChild&) = delete;

  bool started() const { return pid_ > 0; }
  // Still running (not reaped, not a zombie we could reap now).
  bool Running() {
    if (reaped_) return false;
    int st = 0;
    const pid_t r = waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      status_ = st;
      return false;
    }
    return true;
  }
  // Waits until `cond` holds while the child runs; false when it exited first or on timeout.
  bool RunningUntil(const std::function<bool()>& cond, double timeout_s = 120) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      if (cond()) return Running();
      if (!Running()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  // Until the child catches `sig` (its handler is installed: /proc/PID/status SigCgt).
  bool WaitForHandler(int sig, double timeout_s = 60) {
    return RunningUntil([&] { return (CaughtSignals() >> (sig - 1)) & 1ull; }, timeout_s);
  }
  void Signal(int sig) { kill(pid_, sig); }
  // Reaps the child (SIGKILL after timeout_s); exit status, or 128 + signal when it was killed.
  int Wait(double timeout_s = 120) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (Running() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (!reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
      reaped_ = true;
      timed_out_ = true;
    }
    killed_by_signal_ = WIFSIGNALED(status_);
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }
  bool killed_by_signal() const { return killed_by_signal_; }
  bool timed_out() const { return timed_out_; }
  std::string Log(const char* name) const {
    std::ifstream in(log_dir_ / name);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::string Describe() const { return "--- stdout\n" + Log("stdout.txt") + "--- stderr\n" + Log("stderr.txt"); }

 private:
  unsigned long long CaughtSignals() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    std::string line;
    while (std::getline(in, line))
      if (line.rfind("SigCgt:", 0) == 0) return std::stoull(line.substr(7), nullptr, 16);
    return 0;
  }
  std::filesystem::path log_dir_;
  pid_t pid_ = -1;
  int status_ = 0;
  bool reaped_ = false, timed_out_ = false, killed_by_signal_ = false;
};

}  // namespace dkvins::robustness
