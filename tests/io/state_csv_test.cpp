// io/trajectory_io.h: OUT/state.csv written and read back exactly, readable as an EuRoC csv
// trajectory (what `dkvins eval` reads), and its damaged rows reported by file:line.
#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "core/diagnostics.h"
#include "core/error.h"
#include "io/trajectory_io.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {

std::vector<StateCsvRow> RandomStates(int n) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<StateCsvRow> rows(static_cast<size_t>(n));
  Timestamp t = 1403636579763555527;
  for (auto& r : rows) {
    r.state.t = t += 50'000'000;
    r.state.T_W_B = SE3(so3::ExpQuat(Vec3(g(rng), g(rng), g(rng))), Vec3(g(rng), g(rng), g(rng)));
    r.state.v_W = Vec3(g(rng), g(rng), g(rng));
    r.state.gyro_bias = Vec3(g(rng), g(rng), g(rng)) * 1e-3;
    r.state.accel_bias = Vec3(g(rng), g(rng), g(rng)) * 1e-2;
    for (int k = 0; k < 15; ++k) r.sigma(k) = std::abs(g(rng)) * 1e-3;
  }
  rows[1].sigma.tail<9>().setConstant(std::nan(""));  // a frame without velocity/bias sigmas
  return rows;
}

TEST(StateCsv, RoundTripsExactly) {
  const auto path = (test::ScratchDir() / "state.csv").string();
  const auto rows = RandomStates(20);
  WriteStateCsv(path, rows);
  const auto back = ReadStateCsv(path);
  ASSERT_EQ(back.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].state.t, rows[i].state.t);
    EXPECT_LT((back[i].state.T_W_B.t() - rows[i].state.T_W_B.t()).norm(), 1e-15);
    EXPECT_LT(back[i].state.T_W_B.so3().angularDistance(rows[i].state.T_W_B.so3()), 1e-12);
    EXPECT_EQ(back[i].state.v_W, rows[i].state.v_W);
    EXPECT_EQ(back[i].state.gyro_bias, rows[i].state.gyro_bias);
    EXPECT_EQ(back[i].state.accel_bias, rows[i].state.accel_bias);
    for (int k = 0; k < 15; ++k)
      if (std::isnan(rows[i].sigma(k))) EXPECT_TRUE(std::isnan(back[i].sigma(k))) << i << " " << k;
      else EXPECT_EQ(back[i].sigma(k), rows[i].sigma(k)) << i << " " << k;
  }
}

TEST(StateCsv, IsReadAsAnEurocTrajectoryAndAsGroundTruthColumns) {
  const auto path = (test::ScratchDir() / "state.csv").string();
  const auto rows = RandomStates(5);
  WriteStateCsv(path, rows);
  EXPECT_EQ(DetectTrajectoryFormat(path), TrajectoryFormat::kEurocCsv);
  const Trajectory traj = ReadTrajectoryAuto(path);
  ASSERT_EQ(traj.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(traj[i].t, rows[i].state.t);
    EXPECT_LT((traj[i].T_W_B.t() - rows[i].state.T_W_B.t()).norm(), 1e-15);
  }
}

TEST(StateCsv, DamagedRowsAreSkippedWithFileAndLine) {
  const auto path = (test::ScratchDir() / "state.csv").string();
  WriteStateCsv(path, RandomStates(3));
  {
    std::ofstream out(path, std::ios::app);
    out << "1,2,3\n";  // line 5: too few columns
    std::string row = "2000000000000000000,0,0,0,1,0,0,0";
    for (int k = 0; k < 9; ++k) row += ",0";
    for (int k = 0; k < 15; ++k) row += k == 4 ? ",-1" : ",0.1";
    out << row << "\n";  // line 6: negative sigma
  }
  Diagnostics diag;
  const auto rows = ReadStateCsv(path, &diag);
  EXPECT_EQ(rows.size(), 3u);
  std::string text;
  for (const auto& d : diag.items()) text += d.ToString() + "\n";
  EXPECT_NE(text.find("state.csv:5"), std::string::npos) << text;
  EXPECT_NE(text.find("expected 32"), std::string::npos) << text;
  EXPECT_NE(text.find("state.csv:6"), std::string::npos) << text;
  EXPECT_NE(text.find("bad standard deviation '-1' in column 22"), std::string::npos) << text;
}

TEST(StateCsv, MissingFileAndEmptyFileAreErrors) {
  const auto dir = test::ScratchDir();
  EXPECT_THROW(ReadStateCsv((dir / "none.csv").string()), DataError);
  std::ofstream((dir / "empty.csv").string()) << "#header only\n";
  EXPECT_THROW(ReadStateCsv((dir / "empty.csv").string()), DataError);
}

}  // namespace
}  // namespace dkvins::io
