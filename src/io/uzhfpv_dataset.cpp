#include "io/uzhfpv_dataset.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "core/error.h"
#include "io/text_fields.h"
#include "io/trajectory_io.h"

namespace dkvins::io {
namespace fs = std::filesystem;
namespace {

using text::SplitWhitespace;
using text::Trim;

// One of the sequence's text tables: its columns without the optional leading `id`.
struct TableLayout {
  const char* file;     // "imu.txt"
  const char* columns;  // "timestamp ang_vel_x ..." (for messages)
  size_t count;         // number of those columns
};

constexpr TableLayout kLeftImages{"left_images.txt", "timestamp image_name", 2};
constexpr TableLayout kRightImages{"right_images.txt", "timestamp image_name", 2};
constexpr TableLayout kImu{"imu.txt", "timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z", 7};
constexpr TableLayout kGroundTruth{"groundtruth.txt", "timestamp tx ty tz qx qy qz qw", 8};

// Whether the table has the id column: a '#' header line naming the columns says so ("id" first),
// else the first data row does (one column more than the layout). -1 while undecided.
int IdColumnFromHeader(const std::string& comment, size_t count) {
  const std::vector<std::string> names = SplitWhitespace(comment.substr(1));
  if (names.size() == count + 1 && names[0] == "id") return 1;
  if (names.size() == count && names[0] == "timestamp") return 0;
  return -1;
}

// Calls row(fields without the id column, line number) for each data row of dir/layout.file
// with the layout's column count; other rows are dropped with a warning naming file and line.
template <typename F>
void ForEachTableRow(const fs::path& dir, const TableLayout& layout, Diagnostics* diag, F&& row) {
  const std::string path = (dir / layout.file).string();
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open file");
  std::string line;
  int n = 0, has_id = -1;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = Trim(line);
    if (t.empty()) continue;
    if (t[0] == '#') {
      if (has_id < 0) has_id = IdColumnFromHeader(t, layout.count);
      continue;
    }
    std::vector<std::string> f = SplitWhitespace(t);
    if (has_id < 0) has_id = f.size() == layout.count + 1 ? 1 : 0;
    const size_t expected = layout.count + static_cast<size_t>(has_id);
    if (f.size() != expected) {
      diag->Warn(path, n, fmt::format("expected {} columns ({}{}), got {}; row skipped", expected, has_id ? "id " : "",
                                      layout.columns, f.size()));
      continue;
    }
    if (has_id) f.erase(f.begin());
    row(f, path, n);
  }
}

bool ParseStamp(const std::string& text, const std::string& path, int line, Diagnostics* diag, Timestamp* t) {
  if (ParseSecondsToNs(text, t)) return true;
  diag->Warn(path, line, fmt::format("timestamp '{}' is not a number of seconds; row skipped", text));
  return false;
}

// fields[first .. first + n) as finite numbers; false with a warning otherwise.
bool ParseValues(const std::vector<std::string>& f, size_t first, size_t n, const std::string& path, int line,
                 Diagnostics* diag, double* out) {
  for (size_t i = 0; i < n; ++i) {
    if (!text::ParseDouble(f[first + i], &out[i], false)) {
      diag->Warn(path, line, fmt::format("'{}' is not a number; row skipped", f[first + i]));
      return false;
    }
    if (!std::isfinite(out[i])) {
      diag->Warn(path, line, fmt::format("'{}' is not finite; row skipped", f[first + i]));
      return false;
    }
  }
  return true;
}

std::vector<TimedImage> ReadImages(const fs::path& dir, const TableLayout& layout, Timestamp shift, Diagnostics* diag) {
  std::vector<TimedImage> images;
  ForEachTableRow(dir, layout, diag, [&](const std::vector<std::string>& f, const std::string& path, int line) {
    TimedImage im;
    if (!ParseStamp(f[0], path, line, diag, &im.t)) return;
    im.t += shift;
    if (!images.empty() && im.t <= images.back().t) {
      diag->Warn(path, line, fmt::format("timestamp {} does not increase; row dropped", f[0]));
      return;
    }
    const fs::path file = dir / f[1];
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) {
      diag->Warn(path, line, fmt::format("image file {} is missing; row skipped", file.string()));
      return;
    }
    im.path = file.string();
    images.push_back(im);
  });
  return images;
}

ImuSamples ReadImu(const fs::path& dir, const EurocReadOptions& options, Diagnostics* diag) {
  ImuSamples imu;
  ImuOrder order;
  ForEachTableRow(dir, kImu, diag, [&](const std::vector<std::string>& f, const std::string& path, int line) {
    ImuSample s;
    double v[6];
    if (!ParseStamp(f[0], path, line, diag, &s.t) || !ParseValues(f, 1, 6, path, line, diag, v)) return;
    s.gyro = Vec3(v[0], v[1], v[2]);
    s.accel = Vec3(v[3], v[4], v[5]);
    if (AcceptImuSample(s, options, options.imu_noise.rate_hz, {path, line}, &order, diag)) imu.push_back(s);
  });
  return imu;
}

std::vector<GroundTruthState> ReadGroundTruth(const fs::path& dir, Diagnostics* diag) {
  std::vector<GroundTruthState> gt;
  ForEachTableRow(dir, kGroundTruth, diag, [&](const std::vector<std::string>& f, const std::string& path, int line) {
    GroundTruthState g;
    double v[7];
    if (!ParseStamp(f[0], path, line, diag, &g.t) || !ParseValues(f, 1, 7, path, line, diag, v)) return;
    const Quat q(v[6], v[3], v[4], v[5]);  // file order qx qy qz qw
    if (std::abs(q.norm() - 1.0) > 1e-2) {
      diag->Warn(path, line, fmt::format("quaternion norm {:.4f} is not 1; row dropped", q.norm()));
      return;
    }
    if (!gt.empty() && g.t <= gt.back().t) {
      diag->Warn(path, line, fmt::format("timestamp {} does not increase; row dropped", f[0]));
      return;
    }
    g.T_W_B = SE3(q.normalized(), Vec3(v[0], v[1], v[2]));
    gt.push_back(g);
  });
  return gt;
}

}  // namespace

EurocDataset OpenUzhfpvDataset(const std::string& dir, const EurocReadOptions& options) {
  if (const std::string err = options.Check(); !err.empty()) throw ConfigError("UZH-FPV read options: " + err);
  if (options.cameras.empty()) throw ConfigError(dir + ": a UZH-FPV sequence needs a calibration (cam0 at least)");
  if (!options.has_imu_noise) throw ConfigError(dir + ": a UZH-FPV sequence needs the IMU noise (Kalibr imu.yaml)");
  const fs::path d(dir);
  for (const TableLayout* t : {&kLeftImages, &kImu})
    if (!fs::is_regular_file(d / t->file)) throw DataError((d / t->file).string() + ": missing (expected a UZH-FPV sequence)");

  EurocDataset::Parts p;
  p.root = d.string();
  Diagnostics* diag = &p.diagnostics;
  p.cameras.push_back(options.cameras[0]);
  const std::vector<TimedImage> left = ReadImages(d, kLeftImages, options.cam_time_shift_ns, diag);
  if (left.empty()) throw DataError((d / kLeftImages.file).string() + ": no usable image rows");
  std::vector<TimedImage> right;
  if (options.cameras.size() > 1 && fs::is_regular_file(d / kRightImages.file)) {
    p.cameras.push_back(options.cameras[1]);
    right = ReadImages(d, kRightImages, options.cam_time_shift_ns, diag);
  }
  p.frames = PairStereoImages(left, right, {"left", "right", (d / kRightImages.file).string()},
                              options.stereo_tolerance_ns, diag);

  p.has_imu = true;
  p.imu_noise = options.imu_noise;
  p.imu = ReadImu(d, options, diag);
  if (p.imu.empty()) throw DataError((d / kImu.file).string() + ": no usable IMU rows");

  if (options.read_ground_truth && fs::is_regular_file(d / kGroundTruth.file)) {
    p.ground_truth_path = (d / kGroundTruth.file).string();
    p.ground_truth = ReadGroundTruth(d, diag);
  }
  return EurocDataset::FromParts(std::move(p));
}

}  // namespace dkvins::io
