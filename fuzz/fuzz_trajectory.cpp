// TUM / EuRoC trajectory and ground-truth readers, format detection and the exact
// seconds->ns parser on arbitrary text.
#include <cstddef>
#include <cstdint>

#include "core/error.h"
#include "fuzz_files.h"
#include "io/trajectory_io.h"

namespace {
void CheckFinite(const dkvins::Trajectory& t) {
  for (const auto& p : t)
    if (!p.T_W_B.t().allFinite() || !p.T_W_B.so3().coeffs().allFinite()) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace dkvins;
  static const std::string path = fuzz::ScratchPath("traj.txt");
  fuzz::WriteFile(path, data, size);
  Diagnostics diag;
  try { CheckFinite(dkvins::io::ReadTumTrajectory(path, &diag)); } catch (const Error&) {}
  try { CheckFinite(dkvins::io::ReadEurocTrajectory(path, &diag)); } catch (const Error&) {}
  try { CheckFinite(dkvins::io::ReadTrajectoryAuto(path, &diag)); } catch (const Error&) {}
  try {
    for (const auto& g : dkvins::io::ReadGroundTruthCsv(path, &diag))
      if (!g.T_W_B.t().allFinite()) __builtin_trap();
  } catch (const Error&) {
  }
  Timestamp ns;
  const std::string text(reinterpret_cast<const char*>(data), size < 64 ? size : 64);
  if (dkvins::io::ParseSecondsToNs(text, &ns)) {
    // Round trip through the writer's formatting must give the same stamp.
    Timestamp back;
    if (!dkvins::io::ParseSecondsToNs(dkvins::io::FormatNsAsSeconds(ns), &back) || back != ns) __builtin_trap();
  }
  return 0;
}
