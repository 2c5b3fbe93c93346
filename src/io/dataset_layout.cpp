#include "io/dataset_layout.h"

#include <algorithm>
#include <filesystem>
#include <vector>

#include "core/error.h"
#include "io/rosbag/bag_reader.h"
#include "io/rosbag2/sqlite_bag.h"

namespace dkvins::io {
namespace fs = std::filesystem;
namespace {

// The folder holding mav0/ (the path itself, or its parent when the path is mav0/).
fs::path Normal(const std::string& path) {
  fs::path p = fs::path(path).lexically_normal();
  if (p.filename().empty() && p.has_parent_path()) p = p.parent_path();  // "dir/" -> "dir"
  return p;
}

fs::path SequenceRoot(const fs::path& p) {
  std::error_code ec;
  if (fs::is_directory(p / "mav0", ec)) return p;
  if (p.filename() == "mav0" || (fs::is_directory(p / "cam0", ec) && !p.parent_path().empty()))
    return p.parent_path();
  return p;
}

fs::path Mav0(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p / "mav0", ec) ? p / "mav0" : p;
}

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// The YAML files in `dir` whose name starts with `prefix` (sorted).
std::vector<fs::path> YamlFilesStartingWith(const fs::path& dir, const std::string& prefix) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file(ec) && name.rfind(prefix, 0) == 0 && (ext == ".yaml" || ext == ".yml")) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string OneOf(const fs::path& dir, const std::string& prefix) {
  const std::vector<fs::path> found = YamlFilesStartingWith(dir, prefix);
  if (found.size() > 1)
    throw DataError(dir.string() + ": several " + prefix + "*.yaml files (" + found[0].filename().string() + ", " +
                    found[1].filename().string() + "): pass the one to use with --calib / --imu");
  return found.empty() ? "" : found[0].string();
}

}  // namespace

DatasetLayout DetectDatasetLayout(const std::string& path) {
  std::error_code ec;
  const fs::path p = Normal(path);
  if (IsRosbagPath(path)) return DatasetLayout::kRosbag;
  if (IsRosbag2Path(path)) return DatasetLayout::kRosbag2;
  if (fs::is_regular_file(p, ec) && p.extension() == ".csv") return DatasetLayout::kFeatureTrackCsv;
  if (IsFile(p / "left_images.txt") && IsFile(p / "imu.txt")) return DatasetLayout::kUzhfpv;
  const fs::path mav0 = Mav0(p);
  if (IsFile(mav0 / "features0/data.csv") && !fs::exists(mav0 / "cam0/data.csv", ec)) return DatasetLayout::kFeatureSim;
  if (IsFile(mav0 / "mocap0/data.csv") || IsFile(SequenceRoot(p) / "dso/camchain.yaml")) return DatasetLayout::kTumvi;
  return DatasetLayout::kEurocAsl;
}

std::string ToString(DatasetLayout layout) {
  switch (layout) {
    case DatasetLayout::kEurocAsl: return "euroc_asl";
    case DatasetLayout::kTumvi: return "tumvi";
    case DatasetLayout::kUzhfpv: return "uzhfpv";
    case DatasetLayout::kFeatureSim: return "feature_sim";
    case DatasetLayout::kFeatureTrackCsv: return "feature_track_csv";
    case DatasetLayout::kRosbag: return "rosbag";
    case DatasetLayout::kRosbag2: return "rosbag2";
  }
  return "unknown";
}

LayoutCalibrationFiles FindLayoutCalibration(const std::string& path, DatasetLayout layout) {
  LayoutCalibrationFiles f;
  if (layout == DatasetLayout::kTumvi) {
    const fs::path dso = SequenceRoot(Normal(path)) / "dso";
    if (IsFile(dso / "camchain.yaml")) f.camchain = (dso / "camchain.yaml").string();
    if (IsFile(dso / "imu_config.yaml")) f.imu = (dso / "imu_config.yaml").string();
  } else if (layout == DatasetLayout::kUzhfpv) {
    f.camchain = OneOf(Normal(path), "camchain");
    f.imu = OneOf(Normal(path), "imu");
  }
  return f;
}

}  // namespace dkvins::io
