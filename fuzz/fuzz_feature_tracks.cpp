// Feature-track readers: the EqVIO replay csv and the feature-level simulation csv.
#include <cstddef>
#include <cstdint>

#include "core/error.h"
#include "fuzz_files.h"
#include "io/feature_track_reader.h"
#include "io/sim_feature_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  using namespace dkvins;
  static const std::string path = fuzz::ScratchPath("tracks.csv");
  fuzz::WriteFile(path, data, size);
  try {
    const dkvins::io::FeatureTrackLog log = dkvins::io::ReadFeatureTrackCsv(path);
    for (size_t i = 1; i < log.imu.size(); ++i)
      if (log.imu[i].t <= log.imu[i - 1].t) __builtin_trap();
    for (const auto& f : log.frames)
      for (const auto& t : f.features)
        if (!t.xy0.allFinite() || t.track_length < 1) __builtin_trap();
  } catch (const Error&) {
  }
  try {
    Diagnostics diag;
    const auto frames = dkvins::io::ReadSimFeatureCsv(path, &diag);
    for (size_t i = 1; i < frames.size(); ++i)
      if (frames[i].t <= frames[i - 1].t) __builtin_trap();
  } catch (const Error&) {
  }
  return 0;
}
