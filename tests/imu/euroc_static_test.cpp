// Real data: the first 4.7 s of EuRoC V1_01 (the MAV sits still) integrated with biases from a
// static average must predict almost no motion and the ground-truth relative rotation.
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "imu/imu_interval.h"
#include "imu/preintegration.h"
#include "support/test_paths.h"

namespace dkvins::imu {
namespace {

constexpr const char* kMicro = "data/euroc_v101_micro/mav0";

// Rows of a numeric csv (comment lines start with '#'); fails the test naming file:line.
std::vector<std::vector<double>> ReadCsv(const std::filesystem::path& path, size_t columns) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    EXPECT_EQ(row.size(), columns) << path.string() << ":" << line_no;
    if (row.size() == columns) rows.push_back(row);
  }
  return rows;
}

// Timestamps need all 19 digits: re-read them as integers.
Timestamp ParseStamp(const std::string& line) { return std::stoll(line.substr(0, line.find(','))); }

std::vector<Timestamp> ReadStamps(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<Timestamp> out;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out.push_back(ParseStamp(line));
  return out;
}

struct MicroData {
  ImuSamples imu;
  std::vector<Timestamp> gt_stamps;
  std::vector<std::vector<double>> gt_rows;  // t, p(3), q wxyz(4), v(3), bg(3), ba(3)
  NavState GtState(size_t k) const {
    const auto& r = gt_rows[k];
    NavState s;
    s.T_W_B = SE3(Quat(r[4], r[5], r[6], r[7]), Vec3(r[1], r[2], r[3]));
    s.v_W = Vec3(r[8], r[9], r[10]);
    s.bg = Vec3(r[11], r[12], r[13]);
    s.ba = Vec3(r[14], r[15], r[16]);
    return s;
  }
};

MicroData LoadMicro() {
  const auto dir = test::SharedDir() / kMicro;
  const auto imu_path = dir / "imu0" / "data.csv";
  const auto gt_path = dir / "state_groundtruth_estimate0" / "groundtruth_openvins.csv";
  MicroData d;
  const auto imu_rows = ReadCsv(imu_path, 7);
  const auto imu_stamps = ReadStamps(imu_path);
  d.gt_rows = ReadCsv(gt_path, 17);
  d.gt_stamps = ReadStamps(gt_path);
  EXPECT_EQ(imu_rows.size(), imu_stamps.size());
  EXPECT_EQ(d.gt_rows.size(), d.gt_stamps.size());
  for (size_t k = 0; k < imu_rows.size() && k < imu_stamps.size(); ++k) {
    ImuSample s;
    s.t = imu_stamps[k];
    s.gyro = Vec3(imu_rows[k][1], imu_rows[k][2], imu_rows[k][3]);
    s.accel = Vec3(imu_rows[k][4], imu_rows[k][5], imu_rows[k][6]);
    d.imu.push_back(s);
  }
  return d;
}

// Ground-truth state pairs 0.5 s apart (poses, velocities and biases of the OpenVINS-refined
// ground truth) must agree with the preintegrated IMU in physical units: this pins the
// conventions (gravity sign, frames, quaternion order, bias sign) on real data. The whitened
// chi-square is printed but not asserted: the ground-truth biases at the start are off by
// ~0.04 m/s^2 from the static average, which alone gives r_v ~ 0.02 m/s, many sigmas.
TEST(PreintegrationEuroc, GroundTruthPairsAgreeWithPreintegration) {
  DKVINS_REQUIRE_SHARED(kMicro);
  const MicroData d = LoadMicro();
  ASSERT_GT(d.gt_rows.size(), 20u);
  int checked = 0;
  for (size_t i = 0; i + 10 < d.gt_rows.size(); i += 10) {
    const size_t j = i + 10;
    const NavState si = d.GtState(i), sj = d.GtState(j);
    Preintegration p(si.bg, si.ba, ImuNoise{});
    p.Add(SamplesInInterval(d.imu, d.gt_stamps[i], d.gt_stamps[j]));
    ASSERT_NEAR(p.dt(), 0.5, 1e-6);
    const Vec15 r = p.Evaluate(si, sj);
    const double chi2 = (p.sqrt_information() * r).squaredNorm();
    std::printf("EuRoC gt interval %zu-%zu: r_p %.4f m, r_q %.5f rad, r_v %.4f m/s, chi2 %.0f\n", i, j,
                r.segment<3>(kIdxP).norm(), r.segment<3>(kIdxR).norm(), r.segment<3>(kIdxV).norm(), chi2);
    EXPECT_LT(r.segment<3>(kIdxP).norm(), 0.02) << i;
    EXPECT_LT(r.segment<3>(kIdxR).norm(), 0.2 * M_PI / 180.0) << i;
    EXPECT_LT(r.segment<3>(kIdxV).norm(), 0.05) << i;
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

TEST(PreintegrationEuroc, StaticStartPredictsNoMotion) {
  DKVINS_REQUIRE_SHARED(kMicro);
  const MicroData d = LoadMicro();
  const ImuSamples& all = d.imu;
  const auto& gt_stamps = d.gt_stamps;
  ASSERT_GT(all.size(), 1000u);
  ASSERT_GT(gt_stamps.size(), 2u);

  const Timestamp t0 = gt_stamps.front();
  const Timestamp t1 = t0 + FromSeconds(4.7);
  size_t gj = 0;
  while (gj + 1 < gt_stamps.size() && gt_stamps[gj] < t1) ++gj;
  ASSERT_LE(std::llabs(gt_stamps[gj] - t1), 1'000'000) << "no ground truth at t0 + 4.7 s";
  const SE3 T_i = d.GtState(0).T_W_B, T_j = d.GtState(gj).T_W_B;

  ASSERT_TRUE(CoversInterval(all, t0, t1));
  Diagnostics diag;
  const ImuSamples window = SamplesInInterval(all, t0, t1, &diag);
  EXPECT_EQ(diag.NumWarnings(), 0);
  ASSERT_GT(window.size(), 900u);  // 200 Hz * 4.7 s

  // Static average: the gyro reads only its bias (earth rate ~7e-5 rad/s is below it), the
  // accelerometer reads the bias plus gravity's reaction, R_W_B^T (0, 0, 9.81).
  Vec3 mean_g = Vec3::Zero(), mean_a = Vec3::Zero();
  for (const ImuSample& s : window) {
    mean_g += s.gyro;
    mean_a += s.accel;
  }
  mean_g /= static_cast<double>(window.size());
  mean_a /= static_cast<double>(window.size());
  const Vec3 bg = mean_g;
  const Vec3 ba = mean_a - T_i.R().transpose() * (-GravityW());
  EXPECT_LT(ba.norm(), 0.3) << "accelerometer bias implausible: gravity direction or sign wrong?";

  Preintegration p(bg, ba, ImuNoise{});
  p.Add(window);
  EXPECT_EQ(p.num_skipped(), 0);
  EXPECT_NEAR(p.dt(), 4.7, 1e-9);
  NavState si;
  si.T_W_B = T_i;
  si.bg = bg;
  si.ba = ba;
  const NavState sj = p.Predict(si);
  const double displacement = (sj.T_W_B.t() - T_i.t()).norm();
  const double rot_err_deg =
      so3::Log(Quat(sj.T_W_B.so3().conjugate() * T_j.so3())).norm() * 180.0 / M_PI;
  const double gt_rot_deg = so3::Log(Quat(T_i.so3().conjugate() * T_j.so3())).norm() * 180.0 / M_PI;
  std::printf("EuRoC V1_01 static 4.7 s: bg %.4f %.4f %.4f, ba %.4f %.4f %.4f, predicted displacement %.4f m (gt %.4f m), |v| %.4f m/s,"
              " rotation error %.4f deg (gt relative rotation %.4f deg)\n",
              bg.x(), bg.y(), bg.z(), ba.x(), ba.y(), ba.z(), displacement,
              (T_j.t() - T_i.t()).norm(), sj.v_W.norm(), rot_err_deg, gt_rot_deg);
  EXPECT_LT(displacement, 0.05);
  EXPECT_LT(sj.v_W.norm(), 0.05);
  EXPECT_LT(rot_err_deg, 0.5);

  // Without the gyro bias the rotation drifts by |bg| * 4.7 s (~ 21 deg): the check can fail.
  Preintegration raw(Vec3::Zero(), ba, ImuNoise{});
  raw.Add(window);
  NavState si0 = si;
  si0.bg.setZero();
  EXPECT_GT(so3::Log(Quat(raw.Predict(si0).T_W_B.so3().conjugate() * T_j.so3())).norm() * 180.0 / M_PI, 5.0);
}

}  // namespace
}  // namespace dkvins::imu
