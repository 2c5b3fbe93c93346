#include "io/euroc_dataset.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/log.h"
#include "io/png_grey.h"
#include "io/sensor_yaml.h"
#include "io/text_fields.h"

namespace dkvins::io {
namespace fs = std::filesystem;
namespace {

using text::SplitComma;
using text::Trim;
using text::ParseInt64;
// NaN/Inf must parse here: the readers report them with their line.
bool ParseDouble(const std::string& s, double* v) { return text::ParseDouble(s, v, false); }

// Calls row(fields, line_number) for every non-empty, non-comment line of a csv file.
template <typename F>
void ForEachCsvRow(const std::string& path, F&& row) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open file");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    row(SplitComma(t), n);
  }
}

// Reads a numeric row: fields[0] int64 ns timestamp, fields[1..] doubles. Warns and returns
// false on wrong column count or non-numeric text.
bool ParseNumericRow(const std::vector<std::string>& f, size_t columns, const std::string& path, int line,
                     Diagnostics* diag, Timestamp* t, std::vector<double>* values) {
  if (f.size() != columns) {
    diag->Warn(path, line, fmt::format("expected {} columns, got {}; row skipped", columns, f.size()));
    return false;
  }
  if (!ParseInt64(f[0], t)) {
    diag->Warn(path, line, fmt::format("timestamp '{}' is not an integer (ns); row skipped", f[0]));
    return false;
  }
  values->resize(columns - 1);
  for (size_t i = 1; i < columns; ++i) {
    if (!ParseDouble(f[i], &(*values)[i - 1])) {
      diag->Warn(path, line, fmt::format("column {} ('{}') is not a number; row skipped", i + 1, f[i]));
      return false;
    }
    if (!std::isfinite((*values)[i - 1])) {
      diag->Warn(path, line, fmt::format("column {} is not finite ('{}'); row skipped", i + 1, f[i]));
      return false;
    }
  }
  return true;
}

// Drops rows whose stamp does not increase; returns true if t is accepted.
bool AcceptIncreasing(Timestamp t, Timestamp* last, bool* have_last, const std::string& path, int line,
                      Diagnostics* diag) {
  if (*have_last && t <= *last) {
    diag->Warn(path, line,
               fmt::format("timestamp {} {} previous {}; row dropped", t, t == *last ? "duplicates" : "is before",
                           *last));
    return false;
  }
  *last = t;
  *have_last = true;
  return true;
}

using ImageRow = TimedImage;

std::vector<ImageRow> ReadImageList(const fs::path& cam_dir, bool required, Diagnostics* diag) {
  const std::string csv = (cam_dir / "data.csv").string();
  if (!fs::exists(csv)) {
    if (!required) return {};
    throw DataError(csv + ": missing image list");
  }
  std::vector<ImageRow> rows;
  Timestamp last = 0;
  bool have_last = false;
  ForEachCsvRow(csv, [&](const std::vector<std::string>& f, int line) {
    if (f.size() != 2) {
      diag->Warn(csv, line, fmt::format("expected 2 columns (timestamp, filename), got {}; row skipped", f.size()));
      return;
    }
    Timestamp t;
    if (!ParseInt64(f[0], &t)) {
      diag->Warn(csv, line, fmt::format("timestamp '{}' is not an integer (ns); row skipped", f[0]));
      return;
    }
    if (f[1].empty()) {
      diag->Warn(csv, line, "empty file name; row skipped");
      return;
    }
    if (!AcceptIncreasing(t, &last, &have_last, csv, line, diag)) return;
    const fs::path img = cam_dir / "data" / f[1];
    std::error_code ec;
    if (!fs::is_regular_file(img, ec)) {
      diag->Warn(csv, line, fmt::format("image file {} is missing; row skipped", img.string()));
      return;
    }
    rows.push_back({t, img.string()});
  });
  return rows;
}

CameraCalibration ReadCameraYaml(const fs::path& cam_dir) {
  const fs::path yaml = cam_dir / "sensor.yaml";
  if (!fs::exists(yaml)) throw DataError(yaml.string() + ": missing camera calibration");
  try {
    return ReadCameraSensorYaml(yaml.string());
  } catch (const ConfigError& e) {
    throw DataError(e.what());
  }
}

// Ground truth: ASL state_groundtruth_estimate0/data.csv, else the open_vins file there (both 17
// columns), else TUM-VI's mocap0/data.csv (8 columns: t, p, q(w,x,y,z)); empty path when none.
fs::path GroundTruthFile(const fs::path& mav0) {
  for (const char* f : {"state_groundtruth_estimate0/data.csv", "state_groundtruth_estimate0/groundtruth_openvins.csv",
                        "mocap0/data.csv"})
    if (fs::is_regular_file(mav0 / f)) return mav0 / f;
  return {};
}

// Rows t, p(3), q(w,x,y,z)[, v(3), b_w(3), b_a(3)]: 17 columns, or 8 (pose only; velocity and
// biases zero) in a file whose first row has 8.
std::vector<GroundTruthState> ReadGroundTruthRows(const std::string& csv, Diagnostics* diag) {
  std::vector<GroundTruthState> out;
  Timestamp last = 0;
  bool have_last = false;
  size_t columns = 0;
  std::vector<double> v;
  ForEachCsvRow(csv, [&](const std::vector<std::string>& f, int line) {
    if (columns == 0) columns = f.size() == 8 ? 8 : 17;
    Timestamp t;
    if (!ParseNumericRow(f, columns, csv, line, diag, &t, &v)) return;
    v.resize(16, 0.0);
    const Quat q(v[3], v[4], v[5], v[6]);
    if (std::abs(q.norm() - 1.0) > 1e-2) {
      diag->Warn(csv, line, fmt::format("quaternion norm {:.4f} is not 1; row dropped", q.norm()));
      return;
    }
    if (!AcceptIncreasing(t, &last, &have_last, csv, line, diag)) return;
    GroundTruthState g;
    g.t = t;
    g.T_W_B = SE3(q.normalized(), Vec3(v[0], v[1], v[2]));
    g.v_W = Vec3(v[7], v[8], v[9]);
    g.gyro_bias = Vec3(v[10], v[11], v[12]);
    g.accel_bias = Vec3(v[13], v[14], v[15]);
    out.push_back(g);
  });
  return out;
}

}  // namespace

std::vector<StereoFrameRef> PairStereoImages(const std::vector<TimedImage>& left, const std::vector<TimedImage>& right,
                                             const PairingNames& names, Timestamp tolerance_ns, Diagnostics* diag) {
  std::vector<StereoFrameRef> frames;
  std::vector<bool> used(right.size(), false);
  for (const TimedImage& l : left) {
    StereoFrameRef f;
    f.t = l.t;
    f.left_path = l.path;
    if (!right.empty()) {
      auto it = std::lower_bound(right.begin(), right.end(), l.t,
                                 [](const TimedImage& r, Timestamp t) { return r.t < t; });
      long best = -1;
      Timestamp best_dt = tolerance_ns + 1;
      for (auto c : {it, it == right.begin() ? right.end() : it - 1}) {
        if (c == right.end()) continue;
        const Timestamp dt = std::llabs(c->t - l.t);
        const long idx = static_cast<long>(c - right.begin());
        if (dt <= tolerance_ns && dt < best_dt && !used[static_cast<size_t>(idx)]) {
          best = idx;
          best_dt = dt;
        }
      }
      if (best >= 0) {
        used[static_cast<size_t>(best)] = true;
        f.right_path = right[static_cast<size_t>(best)].path;
        f.has_right = true;
      } else {
        diag->Warn(names.right_list, 0,
                   fmt::format("no {} image within {} ns of {} frame {}; frame kept as mono", names.right, tolerance_ns,
                               names.left, l.t));
      }
    }
    frames.push_back(f);
  }
  for (size_t i = 0; i < right.size(); ++i)
    if (!used[i])
      diag->Warn(names.right_list, 0,
                 fmt::format("{} image at {} has no {} partner; ignored", names.right, right[i].t, names.left));
  return frames;
}

bool AcceptImuSample(const ImuSample& s, const EurocReadOptions& options, double rate_hz, const FileLine& where,
                     ImuOrder* order, Diagnostics* diag) {
  const std::string& file = where.file;
  const int line = where.line;
  if (s.gyro.cwiseAbs().maxCoeff() > options.max_abs_gyro) {
    diag->Warn(file, line, fmt::format("|gyro| component {:.4g} rad/s exceeds {:.4g}; row dropped",
                                       s.gyro.cwiseAbs().maxCoeff(), options.max_abs_gyro));
    return false;
  }
  if (s.accel.cwiseAbs().maxCoeff() > options.max_abs_accel) {
    diag->Warn(file, line, fmt::format("|accel| component {:.4g} m/s^2 exceeds {:.4g}; row dropped",
                                       s.accel.cwiseAbs().maxCoeff(), options.max_abs_accel));
    return false;
  }
  const Timestamp prev = order->last;
  const bool had_prev = order->have_last;
  if (!AcceptIncreasing(s.t, &order->last, &order->have_last, file, line, diag)) return false;
  const double gap_ns = options.imu_gap_factor * 1e9 / rate_hz;
  if (had_prev && static_cast<double>(s.t - prev) > gap_ns)
    diag->Warn(file, line, fmt::format("IMU gap of {:.1f} ms before this sample (nominal {:.1f} ms)",
                                       (s.t - prev) * 1e-6, 1e3 / rate_hz));
  return true;
}

EurocDataset EurocDataset::FromParts(Parts parts) {
  EurocDataset ds;
  ds.parts_ = std::move(parts);
  return ds;
}

std::string EurocReadOptions::Check() const {
  if (stereo_tolerance_ns < 0) return "stereo_tolerance_ns must be >= 0";
  if (!(imu_gap_factor > 1.0)) return "imu_gap_factor must be > 1";
  if (!(max_abs_accel > 0.0) || !(max_abs_gyro > 0.0)) return "max_abs_accel and max_abs_gyro must be positive";
  if (cameras.size() > 2) return "at most two cameras (cam0, cam1)";
  return "";
}

EurocDataset EurocDataset::Open(const std::string& dir, const EurocReadOptions& options) {
  const std::string err = options.Check();
  if (!err.empty()) throw ConfigError("EurocReadOptions: " + err);
  fs::path mav0 = fs::path(dir) / "mav0";
  if (!fs::is_directory(mav0)) mav0 = fs::path(dir);
  if (!fs::is_directory(mav0 / "cam0"))
    throw DataError(fmt::format("{}: no mav0/cam0 folder (expected an EuRoC ASL folder)", dir));

  EurocDataset ds;
  ds.parts_.root = mav0.string();
  ds.options_ = options;
  Diagnostics* diag = &ds.parts_.diagnostics;

  // Cameras.
  const bool external = !options.cameras.empty();
  ds.parts_.cameras.push_back(external ? options.cameras[0] : ReadCameraYaml(mav0 / "cam0"));
  std::vector<ImageRow> left = ReadImageList(mav0 / "cam0", options.images_required, diag);
  std::vector<ImageRow> right;
  if (fs::is_directory(mav0 / "cam1") && (!external || options.cameras.size() > 1)) {
    ds.parts_.cameras.push_back(external ? options.cameras[1] : ReadCameraYaml(mav0 / "cam1"));
    right = ReadImageList(mav0 / "cam1", options.images_required, diag);
  }
  for (auto* rows : {&left, &right})
    for (ImageRow& r : *rows) r.t += options.cam_time_shift_ns;
  if (left.empty() && options.images_required) throw DataError((mav0 / "cam0" / "data.csv").string() + ": no usable image rows");

  ds.parts_.frames = PairStereoImages(left, right, {"cam0", "cam1", (mav0 / "cam1" / "data.csv").string()},
                                options.stereo_tolerance_ns, diag);

  // IMU.
  const fs::path imu_dir = mav0 / "imu0";
  if (fs::is_directory(imu_dir)) {
    const fs::path yaml = imu_dir / "sensor.yaml";
    if (options.has_imu_noise) {
      ds.parts_.imu_noise = options.imu_noise;  // the body is the IMU: T_B_I stays identity
    } else {
      if (!fs::exists(yaml)) throw DataError(yaml.string() + ": missing IMU calibration");
      try {
        const ImuCalibration cal = ReadImuSensorYaml(yaml.string());
        ds.parts_.imu_noise = cal.noise;
        ds.parts_.T_B_I = cal.T_B_I;
      } catch (const ConfigError& e) {
        throw DataError(e.what());
      }
    }
    const std::string csv = (imu_dir / "data.csv").string();
    if (!fs::exists(csv)) throw DataError(csv + ": missing IMU data");
    ds.parts_.has_imu = true;
    ImuOrder imu_order;
    std::vector<double> v;
    ForEachCsvRow(csv, [&](const std::vector<std::string>& f, int line) {
      Timestamp t;
      if (!ParseNumericRow(f, 7, csv, line, diag, &t, &v)) return;
      ImuSample s;
      s.t = t;
      s.gyro = Vec3(v[0], v[1], v[2]);
      s.accel = Vec3(v[3], v[4], v[5]);
      if (!AcceptImuSample(s, options, ds.parts_.imu_noise.rate_hz, {csv, line}, &imu_order, diag)) return;
      ds.parts_.imu.push_back(s);
    });
    if (ds.parts_.imu.empty()) throw DataError(csv + ": no usable IMU rows");
  }

  if (options.read_ground_truth) {
    const fs::path gt = GroundTruthFile(mav0);
    if (!gt.empty()) {
      ds.parts_.ground_truth_path = gt.string();
      ds.parts_.ground_truth = ReadGroundTruthRows(gt.string(), diag);
    }
  }
  return ds;
}

int EurocDataset::NumStereoPairs() const {
  return static_cast<int>(
      std::count_if(parts_.frames.begin(), parts_.frames.end(), [](const StereoFrameRef& f) { return f.has_right; }));
}

cv::Mat LoadGreyImage(const std::string& path, int expected_width, int expected_height, Diagnostics* diag) {
  auto warn = [&](const std::string& msg) {
    if (diag)
      diag->Warn(path, 0, msg);
    else
      spdlog::warn("{}: warning: {}", path, msg);
  };
  std::string error;
  const cv::Mat img = io::ReadGreyImageFile(path, &error);
  if (img.empty()) {
    warn("cannot read image: " + error);
    return {};
  }
  if (img.cols != expected_width || img.rows != expected_height) {
    warn(fmt::format("image is {}x{}, calibration says {}x{}", img.cols, img.rows, expected_width, expected_height));
    return {};
  }
  return img;
}

bool EurocDataset::LoadImages(const StereoFrameRef& frame, cv::Mat* left, cv::Mat* right, Diagnostics* diag) const {
  const Camera& c0 = parts_.cameras[0].camera;
  *left = LoadGreyImage(frame.left_path, c0.width(), c0.height(), diag);
  bool ok = !left->empty();
  if (right) {
    right->release();
    if (frame.has_right && parts_.cameras.size() > 1) {
      const Camera& c1 = parts_.cameras[1].camera;
      *right = LoadGreyImage(frame.right_path, c1.width(), c1.height(), diag);
      ok = ok && !right->empty();
    }
  }
  return ok;
}

ImuSamples EurocDataset::ImuBetween(Timestamp t0, Timestamp t1) const {
  auto cmp = [](Timestamp t, const ImuSample& s) { return t < s.t; };
  auto b = std::upper_bound(parts_.imu.begin(), parts_.imu.end(), t0, cmp);
  auto e = std::upper_bound(parts_.imu.begin(), parts_.imu.end(), t1, cmp);
  if (e < b) return {};
  return ImuSamples(b, e);
}

}  // namespace dkvins::io
