// Trajectory files: TUM text, EuRoC csv trajectories and EuRoC/ASL ground-truth csv.
//
//  * TUM:       `t tx ty tz qx qy qz qw`, t in seconds, whitespace separated; lines starting
//               with '#' and blank lines are skipped. A leading integer column (UZH-FPV's
//               groundtruth.txt: `id t tx ty tz qx qy qz qw`) is skipped.
//  * EuRoC csv: `t_ns, px, py, pz, qw, qx, qy, qz[, ...]`, t integer nanoseconds, a '#' header.
//  * Ground truth csv: the ASL `state_groundtruth_estimate0/data.csv` layout (17 columns:
//               timestamp, p_RS_R xyz, q_RS wxyz, v_RS_R xyz, b_w xyz, b_a xyz) and the open_vins
//               variant with header `#time(ns),px,py,pz,qw,...` (same columns). Rows with only
//               the first 8 columns are accepted (velocity and biases are then zero).
//  * State csv: OUT/state.csv of `dkvins run`: the 17 ground-truth columns (the estimate, in the
//               same units) then 15 standard deviations: sigma_p xyz [m], sigma_theta xyz [rad,
//               body frame: R_W_B = R_hat Exp(theta)], sigma_v xyz [m/s], sigma_bg xyz [rad/s],
//               sigma_ba xyz [m/s^2]; "nan" where the back-end has none (no IMU, or no covariance
//               for that frame). Its first 8 columns make it an EuRoC csv trajectory as well.
//
// Readers skip malformed lines (wrong column count, unparsable numbers, NaN/inf, zero
// quaternion) with a warning naming file:line in `diag` (or the log when diag is null), and
// throw DataError when the file cannot be opened or holds no valid pose. Quaternions are
// normalized. Timestamps are parsed exactly from their decimal text (no double rounding).
// Writers write `path.tmp` and rename it over `path`, so a file that exists is complete;
// any failure throws DataError naming the path.
#pragma once
#include <cmath>
#include <string>
#include <vector>

#include "core/diagnostics.h"
#include "core/measurements.h"
#include "core/trajectory.h"

namespace dkvins::io {

enum class TrajectoryFormat { kTum, kEurocCsv };

Trajectory ReadTumTrajectory(const std::string& path, Diagnostics* diag = nullptr);
void WriteTumTrajectory(const std::string& path, const Trajectory& traj);
// The pieces WriteTumTrajectory writes, for writers that stream (io/tum_stream_writer.h):
// the header line and one pose line, both ending with '\n'.
inline constexpr const char* kTumHeaderLine = "# timestamp(s) tx ty tz qx qy qz qw\n";
std::string FormatTumLine(const StampedPose& p);

// Reads the pose columns (first 8) of any EuRoC-style csv, including ground-truth files.
Trajectory ReadEurocTrajectory(const std::string& path, Diagnostics* diag = nullptr);
void WriteEurocTrajectory(const std::string& path, const Trajectory& traj);

std::vector<GroundTruthState> ReadGroundTruthCsv(const std::string& path, Diagnostics* diag = nullptr);
Trajectory ToTrajectory(const std::vector<GroundTruthState>& states);

// By content: the first non-comment line holding a ',' means EuRoC csv, otherwise TUM;
// an empty/comment-only file falls back to the extension (".csv" -> EuRoC csv).
// Throws DataError when the file cannot be opened.
struct StateCsvRow {
  GroundTruthState state;  // t (IMU clock, ns), pose, velocity, biases
  Eigen::Matrix<double, 15, 1> sigma = Eigen::Matrix<double, 15, 1>::Constant(std::nan(""));
};
void WriteStateCsv(const std::string& path, const std::vector<StateCsvRow>& rows);
// Rows with other than 32 columns, bad numbers or a negative/infinite sigma are skipped with a
// warning (file:line); DataError when the file cannot be read or holds no valid row.
std::vector<StateCsvRow> ReadStateCsv(const std::string& path, Diagnostics* diag = nullptr);

TrajectoryFormat DetectTrajectoryFormat(const std::string& path);
Trajectory ReadTrajectoryAuto(const std::string& path, Diagnostics* diag = nullptr);

// Exact decimal text -> nanoseconds ("1403636580.83856", "1.403715529112143517e+09", "-0.5").
// Rounds half away from zero at the nanosecond. Returns false on malformed text or overflow.
bool ParseSecondsToNs(const std::string& text, Timestamp* ns);
// Nanoseconds -> seconds text with exactly 9 decimals ("1403636580.838560000").
std::string FormatNsAsSeconds(Timestamp ns);

}  // namespace dkvins::io
