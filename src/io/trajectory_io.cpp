#include "io/trajectory_io.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "io/text_fields.h"

namespace dkvins::io {
namespace {

using text::ParseDouble;
using text::ParseInt64;
using text::SplitWhitespace;
using text::Trim;
std::vector<std::string> SplitComma(const std::string& s) { return text::SplitComma(s, true); }

std::string ShortestDouble(double v) {
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  if (ec != std::errc()) return fmt::format("{:.17g}", v);
  return std::string(buf, p);
}

// Collects skipped lines; when there is no Diagnostics object the warnings go to the log.
class LineReporter {
 public:
  LineReporter(const std::string& path, Diagnostics* diag) : path_(path), diag_(diag) {}
  void Warn(int line, const std::string& msg) {
    if (diag_) {
      diag_->Warn(path_, line, msg);
    } else {
      spdlog::warn("{}:{}: warning: {}", path_, line, msg);
    }
  }

 private:
  std::string path_;
  Diagnostics* diag_;
};

// Reads the file line by line; `parse` returns an error text for a bad line (empty = ok).
void ForEachDataLine(const std::string& path, Diagnostics* diag,
                     const std::function<std::string(const std::string&)>& parse) {
  std::ifstream in(path);
  if (!in) throw DataError(fmt::format("{}: cannot open trajectory file: {}", path, std::strerror(errno)));
  LineReporter rep(path, diag);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::string err = parse(t);
    if (!err.empty()) rep.Warn(n, err + ", line skipped");
  }
  if (in.bad()) throw DataError(fmt::format("{}:{}: read error", path, n));
}

// Builds a pose from position and quaternion (w, x, y, z); returns an error text if invalid.
std::string MakePose(const double* p, double qw, double qx, double qy, double qz, SE3* T) {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(p[i])) return "non-finite position";
  const double n = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (!std::isfinite(n)) return "non-finite quaternion";
  if (n < 1e-9) return "zero quaternion";
  *T = SE3(Quat(qw / n, qx / n, qy / n, qz / n), Vec3(p[0], p[1], p[2]));
  return "";
}

// Counts duplicated and decreasing timestamps and reports them once.
void CheckOrder(const std::string& path, Diagnostics* diag, const std::vector<Timestamp>& stamps) {
  int dup = 0, back = 0;
  for (size_t i = 1; i < stamps.size(); ++i) {
    if (stamps[i] == stamps[i - 1]) ++dup;
    if (stamps[i] < stamps[i - 1]) ++back;
  }
  LineReporter rep(path, diag);
  if (dup) rep.Warn(0, fmt::format("{} duplicated timestamps (kept)", dup));
  if (back) rep.Warn(0, fmt::format("{} timestamps go backwards (kept in file order)", back));
}

template <typename T>
void RequireNonEmpty(const std::string& path, const std::vector<T>& v) {
  if (v.empty()) throw DataError(fmt::format("{}: no valid pose in file", path));
}

// Every reader ends the same way: at least one row, and a warning if stamps go backwards.
template <typename T>
std::vector<T> Checked(const std::string& path, Diagnostics* diag, std::vector<T> rows) {
  RequireNonEmpty(path, rows);
  std::vector<Timestamp> stamps;
  stamps.reserve(rows.size());
  for (const auto& r : rows) stamps.push_back(r.t);
  CheckOrder(path, diag, stamps);
  return rows;
}

std::optional<std::string> FirstDataLine(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(fmt::format("{}: cannot open trajectory file: {}", path, std::strerror(errno)));
  std::string line;
  while (std::getline(in, line)) {
    const std::string t = Trim(line);
    if (!t.empty() && t[0] != '#') return t;
  }
  return std::nullopt;
}

}  // namespace

bool ParseSecondsToNs(const std::string& text, Timestamp* ns) {
  // value = 0.d1d2d3... * 10^(point + exp); ns keeps (point + exp + 9) digits before rounding.
  size_t i = 0;
  bool neg = false;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) neg = text[i++] == '-';
  std::string digits;
  int point = -1;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (c >= '0' && c <= '9') {
      digits.push_back(c);
    } else if (c == '.' && point < 0) {
      point = static_cast<int>(digits.size());
    } else {
      break;
    }
  }
  if (digits.empty()) return false;
  if (point < 0) point = static_cast<int>(digits.size());
  long exp = 0;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    const char* b = text.data() + i;
    const char* e = text.data() + text.size();
    if (b < e && *b == '+') ++b;
    auto [p, ec] = std::from_chars(b, e, exp);
    if (ec != std::errc() || p != e || exp > 100 || exp < -100) return false;
    i = text.size();
  }
  if (i != text.size()) return false;
  const long keep = point + exp + 9;  // digits forming the integer ns
  unsigned long long v = 0;
  for (long k = 0; k < keep; ++k) {
    const int d = k < static_cast<long>(digits.size()) ? digits[static_cast<size_t>(k)] - '0' : 0;
    if (v > (std::numeric_limits<unsigned long long>::max() - 9) / 10) return false;
    v = v * 10 + static_cast<unsigned>(d);
  }
  if (keep >= 0 && keep < static_cast<long>(digits.size()) && digits[static_cast<size_t>(keep)] >= '5') ++v;
  if (v > static_cast<unsigned long long>(std::numeric_limits<Timestamp>::max())) return false;
  *ns = neg ? -static_cast<Timestamp>(v) : static_cast<Timestamp>(v);
  return true;
}

std::string FormatNsAsSeconds(Timestamp ns) {
  const bool neg = ns < 0;
  const unsigned long long a = neg ? 0ULL - static_cast<unsigned long long>(ns) : static_cast<unsigned long long>(ns);
  return fmt::format("{}{}.{:09d}", neg ? "-" : "", a / 1000000000ULL, a % 1000000000ULL);
}

Trajectory ReadTumTrajectory(const std::string& path, Diagnostics* diag) {
  Trajectory traj;
  ForEachDataLine(path, diag, [&](const std::string& line) -> std::string {
    auto tok = SplitWhitespace(line);
    Timestamp id = 0;  // UZH-FPV's groundtruth.txt: `id t tx ty tz qx qy qz qw`
    if (tok.size() == 9 && ParseInt64(tok[0], &id)) tok.erase(tok.begin());
    if (tok.size() != 8) return fmt::format("expected 8 values (t tx ty tz qx qy qz qw), got {}", tok.size());
    StampedPose sp;
    if (!ParseSecondsToNs(tok[0], &sp.t)) return fmt::format("bad timestamp '{}'", tok[0]);
    double v[7];
    for (int k = 0; k < 7; ++k)
      if (!ParseDouble(tok[static_cast<size_t>(k) + 1], &v[k]))
        return fmt::format("bad number '{}' in column {}", tok[static_cast<size_t>(k) + 1], k + 2);
    const std::string err = MakePose(v, v[6], v[3], v[4], v[5], &sp.T_W_B);
    if (!err.empty()) return err;
    traj.push_back(sp);
    return "";
  });
  return Checked(path, diag, std::move(traj));
}

namespace {

// The ground-truth columns (the first 17, or 8) of tok into *s; returns an error text.
std::string ParseStateColumns(const std::vector<std::string>& tok, size_t columns, GroundTruthState* s) {
  if (!ParseInt64(tok[0], &s->t)) return fmt::format("bad timestamp '{}' (integer ns expected)", tok[0]);
  double v[16] = {0};
  for (size_t k = 1; k < columns; ++k)
    if (!ParseDouble(tok[k], &v[k - 1])) return fmt::format("bad number '{}' in column {}", tok[k], k + 1);
  const std::string err = MakePose(v, v[3], v[4], v[5], v[6], &s->T_W_B);
  if (!err.empty()) return err;
  s->v_W = Vec3(v[7], v[8], v[9]);
  s->gyro_bias = Vec3(v[10], v[11], v[12]);
  s->accel_bias = Vec3(v[13], v[14], v[15]);
  return "";
}

}  // namespace

std::vector<GroundTruthState> ReadGroundTruthCsv(const std::string& path, Diagnostics* diag) {
  std::vector<GroundTruthState> states;
  ForEachDataLine(path, diag, [&](const std::string& line) -> std::string {
    const auto tok = SplitComma(line);
    if (tok.size() != 17 && tok.size() != 8)
      return fmt::format("expected 17 (or 8) comma-separated columns, got {}", tok.size());
    GroundTruthState s;
    const std::string err = ParseStateColumns(tok, tok.size(), &s);
    if (!err.empty()) return err;
    states.push_back(s);
    return "";
  });
  return Checked(path, diag, std::move(states));
}

std::vector<StateCsvRow> ReadStateCsv(const std::string& path, Diagnostics* diag) {
  std::vector<StateCsvRow> rows;
  ForEachDataLine(path, diag, [&](const std::string& line) -> std::string {
    const auto tok = SplitComma(line);
    if (tok.size() != 32) return fmt::format("expected 32 comma-separated columns (state csv), got {}", tok.size());
    StateCsvRow r;
    const std::string err = ParseStateColumns(tok, 17, &r.state);
    if (!err.empty()) return err;
    for (int k = 0; k < 15; ++k) {
      const std::string& text = tok[static_cast<size_t>(17 + k)];
      double v = 0;
      if (!ParseDouble(text, &v, false) || std::isinf(v) || v < 0)
        return fmt::format("bad standard deviation '{}' in column {}", text, 18 + k);
      r.sigma(k) = v;
    }
    rows.push_back(r);
    return "";
  });
  RequireNonEmpty(path, rows);
  std::vector<Timestamp> stamps;
  for (const auto& r : rows) stamps.push_back(r.state.t);
  CheckOrder(path, diag, stamps);
  return rows;
}

void WriteStateCsv(const std::string& path, const std::vector<StateCsvRow>& rows) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],"
           "v_RS_R_x [m s^-1],v_RS_R_y [m s^-1],v_RS_R_z [m s^-1],b_w_RS_S_x [rad s^-1],b_w_RS_S_y [rad s^-1],"
           "b_w_RS_S_z [rad s^-1],b_a_RS_S_x [m s^-2],b_a_RS_S_y [m s^-2],b_a_RS_S_z [m s^-2],"
           "sigma_p_x [m],sigma_p_y [m],sigma_p_z [m],sigma_theta_x [rad],sigma_theta_y [rad],sigma_theta_z [rad],"
           "sigma_v_x [m s^-1],sigma_v_y [m s^-1],sigma_v_z [m s^-1],sigma_bg_x [rad s^-1],sigma_bg_y [rad s^-1],"
           "sigma_bg_z [rad s^-1],sigma_ba_x [m s^-2],sigma_ba_y [m s^-2],sigma_ba_z [m s^-2]\n";
    for (const auto& r : rows) {
      const GroundTruthState& s = r.state;
      const Vec3& t = s.T_W_B.t();
      const Quat q = s.T_W_B.so3().normalized();
      out << s.t;
      for (const double v : {t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z()}) out << ',' << ShortestDouble(v);
      for (const Vec3* v : {&s.v_W, &s.gyro_bias, &s.accel_bias})
        for (int k = 0; k < 3; ++k) out << ',' << ShortestDouble((*v)(k));
      for (int k = 0; k < 15; ++k) out << ',' << (std::isnan(r.sigma(k)) ? std::string("nan") : ShortestDouble(r.sigma(k)));
      out << '\n';
    }
  });
}

Trajectory ToTrajectory(const std::vector<GroundTruthState>& states) {
  Trajectory traj;
  traj.reserve(states.size());
  for (const auto& s : states) traj.push_back({s.t, s.T_W_B});
  return traj;
}

Trajectory ReadEurocTrajectory(const std::string& path, Diagnostics* diag) {
  Trajectory traj;
  ForEachDataLine(path, diag, [&](const std::string& line) -> std::string {
    const auto tok = SplitComma(line);
    if (tok.size() < 8) return fmt::format("expected at least 8 comma-separated columns, got {}", tok.size());
    StampedPose sp;
    if (!ParseInt64(tok[0], &sp.t)) return fmt::format("bad timestamp '{}' (integer ns expected)", tok[0]);
    double v[7];
    for (size_t k = 1; k < 8; ++k)
      if (!ParseDouble(tok[k], &v[k - 1])) return fmt::format("bad number '{}' in column {}", tok[k], k + 1);
    const std::string err = MakePose(v, v[3], v[4], v[5], v[6], &sp.T_W_B);
    if (!err.empty()) return err;
    traj.push_back(sp);
    return "";
  });
  return Checked(path, diag, std::move(traj));
}

void WriteTumTrajectory(const std::string& path, const Trajectory& traj) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << kTumHeaderLine;
    for (const auto& p : traj) out << FormatTumLine(p);
  });
}

std::string FormatTumLine(const StampedPose& p) {
  const Vec3& t = p.T_W_B.t();
  const Quat q = p.T_W_B.so3().normalized();
  std::string line = FormatNsAsSeconds(p.t);
  for (const double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) {
    line += ' ';
    line += ShortestDouble(v);
  }
  line += '\n';
  return line;
}

void WriteEurocTrajectory(const std::string& path, const Trajectory& traj) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
    for (const auto& p : traj) {
      const Vec3& t = p.T_W_B.t();
      const Quat q = p.T_W_B.so3().normalized();
      out << p.t << ',' << ShortestDouble(t.x()) << ',' << ShortestDouble(t.y()) << ',' << ShortestDouble(t.z())
          << ',' << ShortestDouble(q.w()) << ',' << ShortestDouble(q.x()) << ',' << ShortestDouble(q.y()) << ','
          << ShortestDouble(q.z()) << '\n';
    }
  });
}

TrajectoryFormat DetectTrajectoryFormat(const std::string& path) {
  const auto first = FirstDataLine(path);
  if (first) return first->find(',') != std::string::npos ? TrajectoryFormat::kEurocCsv : TrajectoryFormat::kTum;
  return std::filesystem::path(path).extension() == ".csv" ? TrajectoryFormat::kEurocCsv : TrajectoryFormat::kTum;
}

Trajectory ReadTrajectoryAuto(const std::string& path, Diagnostics* diag) {
  return DetectTrajectoryFormat(path) == TrajectoryFormat::kEurocCsv ? ReadEurocTrajectory(path, diag)
                                                                    : ReadTumTrajectory(path, diag);
}

}  // namespace dkvins::io
