#include "pipeline/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

#include <fmt/format.h>

namespace dkvins::pipeline {

ProgressReporter::ProgressReporter(int total, std::string unit)
    : ProgressReporter(
          total, std::move(unit), [](const std::string& s) { std::fputs(s.c_str(), stderr); std::fflush(stderr); },
          isatty(fileno(stderr)) != 0, isatty(fileno(stderr)) != 0 ? 1.0 : 10.0) {}

ProgressReporter::ProgressReporter(int total, std::string unit, Sink sink, bool terminal, double interval_s)
    : total_(total), unit_(std::move(unit)), sink_(std::move(sink)), terminal_(terminal), interval_s_(interval_s) {}

std::string ProgressReporter::FormatDuration(double s) {
  const long t = std::lround(std::max(0.0, s));
  if (t < 60) return fmt::format("{}s", t);
  if (t < 3600) return fmt::format("{}m{:02}s", t / 60, t % 60);
  return fmt::format("{}h{:02}m", t / 3600, (t % 3600) / 60);
}

std::string ProgressReporter::Format(int done, int total, const std::string& unit, double elapsed_s) {
  std::string s = total > 0 ? fmt::format("{}/{} {}", done, total, unit) : fmt::format("{} {}", done, unit);
  if (elapsed_s > 0 && done > 0) {
    const double rate = done / elapsed_s;
    s += fmt::format(", {:.1f} fps", rate);
    if (total > 0 && done < total) s += ", ETA " + FormatDuration((total - done) / rate);
  }
  return s;
}

void ProgressReporter::Update(int done) {
  UpdateAt(done, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
}

void ProgressReporter::UpdateAt(int done, double elapsed_s) {
  // The last frame is left to Finish (one final line, not two).
  if (finished_ || (total_ > 0 && done >= total_) || elapsed_s - last_print_s_ < interval_s_) return;
  last_print_s_ = elapsed_s;
  const std::string line = Format(done, total_, unit_, elapsed_s);
  // Pad in place so a shorter line fully covers the previous one.
  sink_(terminal_ ? fmt::format("\r{:<60}", line) : "progress: " + line + "\n");
}

void ProgressReporter::Finish(int done) {
  FinishAt(done, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
}

void ProgressReporter::FinishAt(int done, double elapsed_s) {
  if (finished_) return;
  finished_ = true;
  const std::string line = Format(done, total_, unit_, elapsed_s) + " in " + FormatDuration(elapsed_s);
  sink_(terminal_ ? fmt::format("\r{:<60}\n", line) : "progress: " + line + "\n");
}

}  // namespace dkvins::pipeline
