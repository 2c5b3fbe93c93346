#include "io/feature_track_reader.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <unordered_map>

#include <fmt/format.h>

#include "core/error.h"
#include "io/text_fields.h"

namespace dkvins::io {
namespace {

using text::Trim;
std::vector<std::string> Split(const std::string& line) { return text::SplitComma(line); }
bool ToDouble(const std::string& s, double* v) { return text::ParseDouble(s, v); }
bool ToInt(const std::string& s, long long* v) {
  Timestamp t;
  if (!text::ParseInt64(s, &t)) return false;
  *v = t;
  return true;
}

// Decimal seconds -> ns without going through a double (a double holds UNIX-epoch seconds only
// to ~0.2 us): "1403715273.2621431" -> 1403715273262143100. Falls back to strtod for exponents.
bool SecondsToNs(const std::string& s, Timestamp* t) {
  double d;
  if (!ToDouble(s, &d)) return false;
  const size_t dot = s.find('.');
  const bool plain = s.find_first_not_of("0123456789.") == std::string::npos && s[0] != '.';
  if (!plain || d < 0.0) {
    *t = FromSeconds(d);
    return true;
  }
  long long whole = 0;
  if (!ToInt(s.substr(0, dot), &whole)) return false;
  long long frac = 0;
  if (dot != std::string::npos) {
    std::string digits = s.substr(dot + 1);
    const bool round_up = digits.size() > 9 && digits[9] >= '5';
    digits.resize(9, '0');
    if (!digits.empty() && !ToInt(digits, &frac)) return false;
    frac += round_up ? 1 : 0;
  }
  *t = static_cast<Timestamp>(whole) * 1'000'000'000 + frac;
  return true;
}

struct Columns {
  int row_type = -1, t_abs = -1, seq = -1, frame_idx = -1, landmark_id = -1, u = -1, v = -1, key = -1, value = -1;
  int g[3] = {-1, -1, -1}, a[3] = {-1, -1, -1};
};

}  // namespace

int FeatureTrackLog::NumObservations() const {
  int n = 0;
  for (const auto& f : frames) n += static_cast<int>(f.features.size());
  return n;
}

namespace {

// The header line (the first non-empty one): every column the format needs, by name.
Columns ReadColumns(std::istream& in, const std::string& path, int* line_no, size_t* ncols) {
  std::string line;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++*line_no;
    if (!Trim(line).empty()) {
      header = Split(Trim(line));
      break;
    }
  }
  if (header.empty()) throw DataError(path + ": empty file (no header line)");
  std::unordered_map<std::string, int> col;
  for (size_t i = 0; i < header.size(); ++i) col[header[i]] = static_cast<int>(i);
  const int header_line = *line_no;
  auto need = [&](const std::string& name) {
    auto it = col.find(name);
    if (it == col.end()) throw DataError(fmt::format("{}:{}: header has no column '{}'", path, header_line, name));
    return it->second;
  };
  Columns c;
  c.row_type = need("row_type");
  c.t_abs = need("t_abs");
  c.seq = need("seq");
  c.frame_idx = need("frame_idx");
  c.landmark_id = need("landmark_id");
  c.u = need("u_norm");
  c.v = need("v_norm");
  c.key = need("key");
  c.value = need("value");
  const char* gn[3] = {"gx", "gy", "gz"};
  const char* an[3] = {"ax", "ay", "az"};
  for (int i = 0; i < 3; ++i) {
    c.g[i] = need(gn[i]);
    c.a[i] = need(an[i]);
  }
  *ncols = header.size();
  return c;
}

// Vision rows are collected per frame (a run of equal seq), finished when the run ends.
struct Obs {
  FeatureId id;
  Vec2 xy;
  int line;
};
struct PendingFrame {
  bool active = false;
  long long seq = 0, frame_idx = 0;
  double t_abs = 0.0;
  Timestamp t_ns = 0;
  int first_line = 0;
  std::vector<Obs> obs;
};

// The data rows: meta into log.meta, imu into log.imu (in increasing time), vision_feature rows
// into frames; bad rows are skipped with a diagnostic naming the line.
class RowReader {
 public:
  RowReader(const std::string& path, const Columns& c, size_t ncols, FeatureTrackLog* log)
      : path_(path), c_(c), ncols_(ncols), log_(log), diag_(log->diagnostics) {}

  void Row(const std::string& trimmed, int line_no) {
    const std::vector<std::string> f = Split(trimmed);
    if (f.size() != ncols_) {
      diag_.Warn(path_, line_no, fmt::format("expected {} fields, got {}; row skipped", ncols_, f.size()));
      return;
    }
    const std::string& type = f[static_cast<size_t>(c_.row_type)];
    auto field = [&](int i) -> const std::string& { return f[static_cast<size_t>(i)]; };
    if (type == "meta") {
      if (field(c_.key).empty()) {
        diag_.Warn(path_, line_no, "meta row without a key; skipped");
        return;
      }
      log_->meta[field(c_.key)] = field(c_.value);
      return;
    }
    if (type != "imu" && type != "vision_feature") {
      diag_.Error(path_, line_no, fmt::format("unknown row_type '{}'; row skipped", type));
      return;
    }
    double t_abs;
    Timestamp t_ns;
    if (!ToDouble(field(c_.t_abs), &t_abs) || !SecondsToNs(field(c_.t_abs), &t_ns)) {
      diag_.Warn(path_, line_no, fmt::format("t_abs '{}' is not a number; row skipped", field(c_.t_abs)));
      return;
    }
    if (type == "imu")
      ImuRow(field, t_abs, t_ns, line_no);
    else
      VisionRow(field, t_abs, t_ns, line_no);
  }

  // The frames read, each with its first line, once the last row is in.
  std::vector<PendingFrame> Finish() {
    Flush();
    return std::move(frames_);
  }

 private:
  template <typename Field>
  void ImuRow(const Field& field, double t_abs, Timestamp t_ns, int line_no) {
    if (cur_.active) Flush();
    double g[3], a[3];
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) ok = ToDouble(field(c_.g[i]), &g[i]) && ToDouble(field(c_.a[i]), &a[i]);
    if (!ok) {
      diag_.Warn(path_, line_no, "imu row with a missing, non-numeric or non-finite reading; row skipped");
      return;
    }
    ImuSample s;
    s.t = t_ns;
    s.gyro = Vec3(g[0], g[1], g[2]);
    s.accel = Vec3(a[0], a[1], a[2]);
    if (s.gyro.cwiseAbs().maxCoeff() > 1e2 || s.accel.cwiseAbs().maxCoeff() > 1e3) {
      diag_.Warn(path_, line_no, "imu reading out of range (|gyro| > 100 rad/s or |accel| > 1000 m/s^2); row skipped");
      return;
    }
    if (!log_->imu.empty() && s.t <= log_->imu.back().t) {
      diag_.Warn(path_, line_no, fmt::format("imu time {} does not increase; row dropped", t_abs));
      return;
    }
    log_->imu.push_back(s);
  }

  template <typename Field>
  void VisionRow(const Field& field, double t_abs, Timestamp t_ns, int line_no) {
    long long seq, frame_idx, id;
    double u, v;
    if (!ToInt(field(c_.seq), &seq) || !ToInt(field(c_.frame_idx), &frame_idx) || !ToInt(field(c_.landmark_id), &id) ||
        id < 0) {
      diag_.Warn(path_, line_no, "vision_feature row with a bad seq, frame_idx or landmark_id; row skipped");
      return;
    }
    if (!ToDouble(field(c_.u), &u) || !ToDouble(field(c_.v), &v)) {
      diag_.Warn(path_, line_no, "vision_feature row with a missing or non-numeric u_norm/v_norm; row skipped");
      return;
    }
    if (cur_.active && seq != cur_.seq) Flush();
    if (!cur_.active) {
      cur_.active = true;
      cur_.seq = seq;
      cur_.frame_idx = frame_idx;
      cur_.t_abs = t_abs;
      cur_.t_ns = t_ns;
      cur_.first_line = line_no;
    } else if (frame_idx != cur_.frame_idx || t_ns != cur_.t_ns) {
      diag_.Warn(path_, line_no,
                 fmt::format("row of frame seq {} has frame_idx {} / t_abs {} but the frame started at line {} with "
                             "frame_idx {} / t_abs {}; row skipped",
                             seq, frame_idx, field(c_.t_abs), cur_.first_line, cur_.frame_idx, cur_.t_abs));
      return;
    }
    cur_.obs.push_back({static_cast<FeatureId>(id), Vec2(u, v), line_no});
  }

  void Flush() {
    if (cur_.active) frames_.push_back(cur_);
    cur_ = PendingFrame{};
  }

  const std::string& path_;
  const Columns c_;
  const size_t ncols_;
  FeatureTrackLog* log_;
  Diagnostics& diag_;
  PendingFrame cur_;
  std::vector<PendingFrame> frames_;
};

// The camera (pinhole, no distortion), the camera-IMU extrinsics and t0 from the meta rows.
void ReadMetaCalibration(const std::string& path, FeatureTrackLog* log) {
  auto meta_num = [&](const std::string& key) {
    auto it = log->meta.find(key);
    double v;
    if (it == log->meta.end()) throw DataError(fmt::format("{}: missing meta key '{}'", path, key));
    if (!ToDouble(it->second, &v))
      throw DataError(fmt::format("{}: meta key '{}' = '{}' is not a number", path, key, it->second));
    return v;
  };
  CameraIntrinsics& k = log->intrinsics;
  k.distortion = DistortionModel::kNone;
  k.coeffs.clear();
  k.fx = meta_num("camera_fx");
  k.fy = meta_num("camera_fy");
  k.cx = meta_num("camera_cx");
  k.cy = meta_num("camera_cy");
  if (log->meta.count("camera_width")) k.width = static_cast<int>(meta_num("camera_width"));
  if (log->meta.count("camera_height")) k.height = static_cast<int>(meta_num("camera_height"));
  const std::string kerr = k.Check();
  if (!kerr.empty()) throw DataError(fmt::format("{}: meta camera_*: {}", path, kerr));
  const Quat q(meta_num("T_ci_qw"), meta_num("T_ci_qx"), meta_num("T_ci_qy"), meta_num("T_ci_qz"));
  if (std::abs(q.norm() - 1.0) > 1e-6)
    throw DataError(fmt::format("{}: meta T_ci_q* is not a unit quaternion (norm {})", path, q.norm()));
  log->T_B_C = SE3(q, Vec3(meta_num("T_ci_tx"), meta_num("T_ci_ty"), meta_num("T_ci_tz")));
  if (log->meta.count("t0_abs") && !SecondsToNs(log->meta["t0_abs"], &log->t0))
    throw DataError(fmt::format("{}: meta key 't0_abs' = '{}' is not a number", path, log->meta["t0_abs"]));
}

// The frames in increasing time: ids sorted, duplicates dropped, track lengths counted.
void BuildFrames(const std::string& path, std::vector<PendingFrame> pending, FeatureTrackLog* log) {
  const CameraIntrinsics& k = log->intrinsics;
  std::unordered_map<FeatureId, int> seen;
  for (PendingFrame& pf : pending) {
    const Timestamp t = pf.t_ns;
    if (!log->frames.empty() && t <= log->frames.back().t) {
      log->diagnostics.Warn(path, pf.first_line, fmt::format("frame {} time does not increase; frame dropped", pf.frame_idx));
      continue;
    }
    std::stable_sort(pf.obs.begin(), pf.obs.end(), [](const Obs& a, const Obs& b) { return a.id < b.id; });
    FeatureFrame fr;
    fr.t = t;
    for (size_t i = 0; i < pf.obs.size(); ++i) {
      const Obs& o = pf.obs[i];
      if (i > 0 && o.id == pf.obs[i - 1].id) {
        log->diagnostics.Warn(path, o.line, fmt::format("landmark {} appears twice in frame {}; row dropped", o.id, pf.frame_idx));
        continue;
      }
      TrackedFeature tf;
      tf.id = o.id;
      tf.xy0 = o.xy;
      tf.uv0 = Vec2(k.fx * o.xy.x() + k.cx, k.fy * o.xy.y() + k.cy);
      tf.track_length = ++seen[o.id];
      if (tf.track_length == 1) ++fr.num_new;
      fr.features.push_back(tf);
    }
    log->frames.push_back(std::move(fr));
  }
}

}  // namespace

FeatureTrackLog ReadFeatureTrackCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open file");
  FeatureTrackLog log;
  int line_no = 0;
  size_t ncols = 0;
  const Columns c = ReadColumns(in, path, &line_no, &ncols);
  RowReader rows(path, c, ncols, &log);
  std::string line;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = Trim(line);
    if (!t.empty()) rows.Row(t, line_no);
  }
  std::vector<PendingFrame> pending = rows.Finish();
  ReadMetaCalibration(path, &log);
  BuildFrames(path, std::move(pending), &log);
  return log;
}

}  // namespace dkvins::io
