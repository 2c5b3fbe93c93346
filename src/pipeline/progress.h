// Progress of a long run on stderr: "120/2912 frames, 14.2 fps, ETA 3m17s", refreshed about once a
// second in place ('\r') on a terminal; on a redirected stderr (a log file) plain lines, one every
// 10 s, so logs hold no '\r' and stay short.
#pragma once
#include <chrono>
#include <functional>
#include <string>

namespace dkvins::pipeline {

class ProgressReporter {
 public:
  using Sink = std::function<void(const std::string&)>;
  // total <= 0: unknown (no ETA). Writes to stderr, in place when stderr is a terminal.
  ProgressReporter(int total, std::string unit);
  // For tests: explicit sink, terminal mode and refresh interval.
  ProgressReporter(int total, std::string unit, Sink sink, bool terminal, double interval_s);

  void Update(int done);                      // prints when the interval has passed
  void UpdateAt(int done, double elapsed_s);  // same with an explicit clock (tests)
  void Finish(int done);                      // final line (always printed once)
  void FinishAt(int done, double elapsed_s);

  // "120/2912 frames, 14.2 fps, ETA 3m17s" (rate and ETA once there is one).
  static std::string Format(int done, int total, const std::string& unit, double elapsed_s);
  static std::string FormatDuration(double s);  // "45s", "3m17s", "1h02m"

 private:
  int total_;
  std::string unit_;
  Sink sink_;
  bool terminal_;
  double interval_s_;
  double last_print_s_ = -1e9;
  bool finished_ = false;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace dkvins::pipeline
