#include "loop/loop_options.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::loop {

// Parsing of LoopDetectorOptions::fundamental lives with the options (the option fuzzer links
// this file without the detector).
std::string ToString(FundamentalCheck f) {
  return f == FundamentalCheck::kAuto ? "auto" : f == FundamentalCheck::kAlways ? "always" : "never";
}

FundamentalCheck ParseFundamentalCheck(const std::string& s) {
  if (s == "auto") return FundamentalCheck::kAuto;
  if (s == "always") return FundamentalCheck::kAlways;
  if (s == "never") return FundamentalCheck::kNever;
  throw ConfigError("must be auto, always or never, got '" + s + "'");
}


std::string ToString(PoseGraphMode m) { return m == PoseGraphMode::k4Dof ? "4dof" : "6dof"; }

PoseGraphMode ParsePoseGraphMode(const std::string& s) {
  if (s == "4dof") return PoseGraphMode::k4Dof;
  if (s == "6dof") return PoseGraphMode::k6Dof;
  throw ConfigError("must be 4dof or 6dof, got '" + s + "'");
}

std::string LoopOptions::Check() const {
  const auto& d = detector;
  if (exclude_recent_s < 0) return fmt::format("loop.exclude_recent_s must be >= 0, got {}", exclude_recent_s);
  if (!(describe_interval_s >= 0))
    return fmt::format("loop.describe_interval_s must be >= 0, got {}", describe_interval_s);
  if (d.exclude_recent < 1) return fmt::format("loop.exclude_recent must be >= 1, got {}", d.exclude_recent);
  if (!(d.min_score >= 0 && d.min_score <= 1)) return fmt::format("loop.min_score must be in [0, 1], got {}", d.min_score);
  if (!(d.min_relative_score >= 0 && d.min_relative_score <= 1))
    return fmt::format("loop.min_relative_score must be in [0, 1], got {}", d.min_relative_score);
  if (d.min_inliers < 6) return fmt::format("loop.min_inliers must be >= 6, got {}", d.min_inliers);
  if (d.min_matches < 1) return fmt::format("loop.min_matches must be >= 1, got {}", d.min_matches);
  if (!(d.ransac_px > 0)) return fmt::format("loop.ransac_px must be > 0, got {}", d.ransac_px);
  if (!(d.fundamental_px > 0)) return fmt::format("loop.fundamental_px must be > 0, got {}", d.fundamental_px);
  if (!(d.ratio > 0 && d.ratio <= 1)) return fmt::format("loop.ratio must be in (0, 1], got {}", d.ratio);
  if (d.max_hamming < 1) return fmt::format("loop.max_hamming must be >= 1, got {}", d.max_hamming);
  if (d.island < 0) return fmt::format("loop.island must be >= 0, got {}", d.island);
  if (d.max_verify < 1) return fmt::format("loop.max_verify must be >= 1, got {}", d.max_verify);
  if (d.fv_levels_up < 0) return fmt::format("loop.fv_levels_up must be >= 0, got {}", d.fv_levels_up);
  if (!(d.max_translation_m > 0))
    return fmt::format("loop.max_translation_m must be > 0, got {}", d.max_translation_m);
  if (optimize_every < 1) return fmt::format("loop.optimize_every must be >= 1, got {}", optimize_every);
  const std::string e = describer.Check();
  if (!e.empty()) return "loop: " + e;
  return "";
}

void LoopOptions::Load(const ConfigNode& n) {
  LoadFields(n, this);
  if (n.Has("vocabulary")) config_dir = std::filesystem::path(n.file()).parent_path().string();
  if (descriptor != "frontend" && descriptor != "orb")
    throw ConfigError(n.file() + ": loop.descriptor must be frontend or orb, got '" + descriptor + "'");
}

void LoopOptions::Save(YAML::Node& n) const { SaveFields(*this, n); }

bool LoopOptions::operator==(const LoopOptions& o) const { return FieldsEqual(*this, o); }

namespace {
namespace fs = std::filesystem;

fs::path ExeDir() {
  char buf[4096];
  const ssize_t len = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (len <= 0) return {};
  buf[len] = 0;
  return fs::path(buf).parent_path();
}

std::vector<fs::path> Candidates(const std::string& configured, const std::string& config_dir) {
  std::vector<fs::path> c;
  const fs::path exe_dir = ExeDir();
  if (!configured.empty()) {
    const fs::path p(configured);
    if (p.is_absolute()) return {p};
    if (!config_dir.empty()) c.push_back(fs::path(config_dir) / p);
    if (!exe_dir.empty()) c.push_back(exe_dir / p);
    return c;
  }
  if (!exe_dir.empty()) {
    c.push_back(exe_dir / "vocab/orb_default.bin");
    // Test executables live in <build>/tests/<module>/.
    c.push_back(exe_dir / "../../vocab/orb_default.bin");
  }
  if (const char* b = std::getenv("DKVINS_BINARY_DIR")) c.push_back(fs::path(b) / "vocab/orb_default.bin");
  return c;
}
}  // namespace

std::string FindVocabulary(const std::string& configured, const std::string& config_dir) {
  std::error_code ec;
  for (const auto& c : Candidates(configured, config_dir))
    if (fs::is_regular_file(c, ec)) return fs::weakly_canonical(c, ec).string();
  return "";
}

std::string VocabularySearchPlaces(const std::string& configured, const std::string& config_dir) {
  std::string s;
  std::error_code ec;
  for (const auto& c : Candidates(configured, config_dir)) {
    const fs::path n = c.lexically_normal();
    s += (s.empty() ? "" : ", ") + n.string();
  }
  return s;
}

}  // namespace dkvins::loop
