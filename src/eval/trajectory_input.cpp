#include "eval/trajectory_input.h"

#include <filesystem>

#include "core/error.h"
#include "io/trajectory_io.h"

namespace dkvins::eval {

Trajectory ReadTrajectoryInput(const std::string& path, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string name = what + " " + path;
  if (fs::is_directory(path, ec)) {
    std::string hint;
    for (const char* f : {"trajectory.tum", "mav0/state_groundtruth_estimate0/data.csv", "mav0/mocap0/data.csv", "groundtruth.txt"})
      if (fs::is_regular_file(fs::path(path) / f, ec)) hint = ", e.g. " + (fs::path(path) / f).string();
    throw DataError(name + ": is a folder, expected a trajectory file (TUM or EuRoC csv)" + hint);
  }
  if (!fs::exists(path, ec)) throw DataError(name + ": not found");
  Trajectory t;
  try {
    t = io::ReadTrajectoryAuto(path);
  } catch (const DataError& e) {
    std::string m = e.what();
    if (m.find("no valid pose") != std::string::npos) m += " (not a TUM or EuRoC csv trajectory?)";
    throw DataError(what + " " + m);
  }
  if (t.empty()) throw DataError(name + ": no poses (not a TUM or EuRoC csv trajectory?)");
  return t;
}

}  // namespace dkvins::eval
