#include "io/trajectory_io.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_paths.h"

namespace dkvins::io {
namespace {

namespace fs = std::filesystem;

void WriteFile(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

Trajectory RandomTrajectory(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Trajectory t;
  Timestamp stamp = 1403636579763555527;
  for (int i = 0; i < n; ++i) {
    stamp += 5000000 + static_cast<Timestamp>(std::abs(g(rng)) * 1000);
    t.push_back({stamp, SE3(so3::ExpQuat(Vec3(g(rng), g(rng), g(rng))), Vec3(g(rng), g(rng), g(rng)) * 3.0)});
  }
  return t;
}

void ExpectSameTrajectory(const Trajectory& a, const Trajectory& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t) << i;
    EXPECT_EQ(a[i].T_W_B.t(), b[i].T_W_B.t()) << i;
    EXPECT_LT(a[i].T_W_B.so3().angularDistance(b[i].T_W_B.so3()), 1e-15) << i;
  }
}

TEST(SecondsText, ParsesExactlyToNanoseconds) {
  Timestamp ns = 0;
  ASSERT_TRUE(ParseSecondsToNs("1403636580.83856", &ns));
  EXPECT_EQ(ns, 1403636580838560000);
  ASSERT_TRUE(ParseSecondsToNs("1.403715529112143517e+09", &ns));
  EXPECT_EQ(ns, 1403715529112143517);
  ASSERT_TRUE(ParseSecondsToNs("1403715529.1121435175", &ns));  // rounds half up at the ns
  EXPECT_EQ(ns, 1403715529112143518);
  ASSERT_TRUE(ParseSecondsToNs("-0.5", &ns));
  EXPECT_EQ(ns, -500000000);
  ASSERT_TRUE(ParseSecondsToNs("12", &ns));
  EXPECT_EQ(ns, 12000000000);
  ASSERT_TRUE(ParseSecondsToNs("1E-9", &ns));
  EXPECT_EQ(ns, 1);
  ASSERT_TRUE(ParseSecondsToNs(".25", &ns));
  EXPECT_EQ(ns, 250000000);
  for (const char* bad : {"", "abc", "1.2.3", "1e", "12s", "nan", "1e30", "--1"}) EXPECT_FALSE(ParseSecondsToNs(bad, &ns)) << bad;
  EXPECT_EQ(FormatNsAsSeconds(1403636580838560000), "1403636580.838560000");
  EXPECT_EQ(FormatNsAsSeconds(-1), "-0.000000001");
}

TEST(TumTrajectory, RoundTripsTimestampsAndPosesExactly) {
  const fs::path dir = test::ScratchDir();
  const Trajectory t = RandomTrajectory(50, 3);
  WriteTumTrajectory((dir / "t.txt").string(), t);
  EXPECT_FALSE(fs::exists(dir / "t.txt.tmp"));
  ExpectSameTrajectory(ReadTumTrajectory((dir / "t.txt").string()), t);
}

TEST(TumTrajectory, SkipsCommentsBlankLinesAndNormalizesQuaternions) {
  const fs::path p = test::ScratchDir() / "t.txt";
  WriteFile(p, "# time x y z qx qy qz qw\n\n  \n1.5 1 2 3 0 0 0 2\r\n# mid comment\n2.0 4 5 6 0 0 2 0\n");
  Diagnostics diag;
  const Trajectory t = ReadTumTrajectory(p.string(), &diag);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(diag.NumWarnings(), 0);
  EXPECT_EQ(t[0].t, 1500000000);
  EXPECT_EQ(t[0].T_W_B.t(), Vec3(1, 2, 3));
  EXPECT_NEAR(t[0].T_W_B.so3().w(), 1.0, 1e-15);
  EXPECT_NEAR(t[1].T_W_B.so3().z(), 1.0, 1e-15);
  EXPECT_NEAR(t[1].T_W_B.so3().norm(), 1.0, 1e-15);
}

TEST(TumTrajectory, SkipsMalformedLinesWithFileAndLineWarnings) {
  const fs::path p = test::ScratchDir() / "bad.txt";
  WriteFile(p,
            "1.0 0 0 0 0 0 0 1\n"
            "2.0 0 0 0 0 0 1\n"          // 7 values
            "3.0 0 nan 0 0 0 0 1\n"      // NaN position
            "4.0 0 0 0 0 0 0 0\n"        // zero quaternion
            "5.x 0 0 0 0 0 0 1\n"        // bad stamp
            "6.0 0 0 0 0 0 0 1\n");
  Diagnostics diag;
  const Trajectory t = ReadTumTrajectory(p.string(), &diag);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].t, 6000000000);
  ASSERT_EQ(diag.NumWarnings(), 4);
  EXPECT_EQ(diag.items()[0].line, 2);
  EXPECT_EQ(diag.items()[1].line, 3);
  EXPECT_EQ(diag.items()[2].line, 4);
  EXPECT_EQ(diag.items()[3].line, 5);
  EXPECT_EQ(diag.items()[0].file, p.string());
  EXPECT_TRUE(diag.Contains("expected 8 values"));
  EXPECT_TRUE(diag.Contains("bad number 'nan'"));
  EXPECT_TRUE(diag.Contains("zero quaternion"));
  EXPECT_TRUE(diag.Contains("bad timestamp"));
}

TEST(TumTrajectory, NoValidPoseOrMissingFileIsDataError) {
  const fs::path dir = test::ScratchDir();
  WriteFile(dir / "empty.txt", "# only a header\n1 2 3\n");
  Diagnostics diag;
  try {
    ReadTumTrajectory((dir / "empty.txt").string(), &diag);
    FAIL() << "expected DataError";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.txt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadTumTrajectory((dir / "missing.txt").string()), DataError);
  EXPECT_THROW(ReadTrajectoryAuto((dir / "missing.txt").string()), DataError);
}

TEST(TrajectoryWriters, UnwritableDestinationIsDataErrorAndLeavesNoFile) {
  const fs::path dir = test::ScratchDir();
  const fs::path p = dir / "no_such_dir" / "t.txt";
  const Trajectory t = RandomTrajectory(3, 1);
  EXPECT_THROW(WriteTumTrajectory(p.string(), t), DataError);
  EXPECT_THROW(WriteEurocTrajectory(p.string(), t), DataError);
  EXPECT_FALSE(fs::exists(p));
  // A directory in the way of the final name: the rename fails, the temp file is cleaned up.
  fs::create_directories(dir / "blocked.txt" / "x");
  EXPECT_THROW(WriteTumTrajectory((dir / "blocked.txt").string(), t), DataError);
  EXPECT_FALSE(fs::exists(dir / "blocked.txt.tmp"));
}

TEST(EurocTrajectory, RoundTripsAndIsAutoDetected) {
  const fs::path dir = test::ScratchDir();
  const Trajectory t = RandomTrajectory(40, 5);
  WriteEurocTrajectory((dir / "t.csv").string(), t);
  ExpectSameTrajectory(ReadEurocTrajectory((dir / "t.csv").string()), t);
  EXPECT_EQ(DetectTrajectoryFormat((dir / "t.csv").string()), TrajectoryFormat::kEurocCsv);
  ExpectSameTrajectory(ReadTrajectoryAuto((dir / "t.csv").string()), t);
  // Content wins over the extension.
  WriteTumTrajectory((dir / "tum.csv").string(), t);
  EXPECT_EQ(DetectTrajectoryFormat((dir / "tum.csv").string()), TrajectoryFormat::kTum);
  ExpectSameTrajectory(ReadTrajectoryAuto((dir / "tum.csv").string()), t);
}

TEST(EurocTrajectory, SkipsMalformedRowsAndRejectsFractionalStamps) {
  const fs::path p = test::ScratchDir() / "bad.csv";
  WriteFile(p,
            "#timestamp [ns],x,y,z,qw,qx,qy,qz\n"
            "1000,0,0,0,1,0,0,0\n"
            "1000.5,0,0,0,1,0,0,0\n"       // not integer ns
            "2000,0,0,0,1,0\n"             // too few columns
            "3000,0,0,inf,1,0,0,0\n"       // non-finite
            "4000, 1 , 2 , 3 ,1,0,0,0,\n");  // spaces and a trailing comma are fine
  Diagnostics diag;
  const Trajectory t = ReadEurocTrajectory(p.string(), &diag);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].t, 4000);
  EXPECT_EQ(t[1].T_W_B.t(), Vec3(1, 2, 3));
  ASSERT_EQ(diag.NumWarnings(), 3);
  EXPECT_EQ(diag.items()[0].line, 3);
  EXPECT_NE(diag.items()[0].ToString().find(p.string() + ":3: warning: bad timestamp"), std::string::npos)
      << diag.items()[0].ToString();
}

TEST(TumTrajectory, WritesNineDecimalSecondsAndScalarLastQuaternion) {
  const fs::path p = test::ScratchDir() / "t.txt";
  WriteTumTrajectory(p.string(), {{1403636580838560001, SE3(Quat(-0.5, 0.5, 0.5, 0.5), Vec3(0.1, -2, 3e-7))}});
  std::ifstream in(p);
  std::string header, line;
  std::getline(in, header);
  std::getline(in, line);
  EXPECT_EQ(header[0], '#');
  EXPECT_EQ(line, "1403636580.838560001 0.1 -2 3e-07 0.5 0.5 0.5 -0.5");
}

TEST(GroundTruthCsv, ReadsAslAndOpenVinsLayouts) {
  const fs::path dir = test::ScratchDir();
  WriteFile(dir / "asl.csv",
            "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
            "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
            "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n"
            "1403715524907143168,0.515356,1.996773,0.971104,0.161996,0.789985,-0.205376,0.554528,-0.002276,"
            "-0.009616,-0.005214,-0.002153,0.020744,0.075806,-0.013337,0.103464,0.093086\n"
            "1403715524912143104,1,2,3,1,0,0,0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8\n");  // 16 columns: bad
  Diagnostics diag;
  const auto s = ReadGroundTruthCsv((dir / "asl.csv").string(), &diag);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(diag.NumWarnings(), 1);
  EXPECT_EQ(diag.items()[0].line, 3);
  EXPECT_EQ(s[0].t, 1403715524907143168);
  EXPECT_TRUE(s[0].T_W_B.t().isApprox(Vec3(0.515356, 1.996773, 0.971104)));
  const Quat q = Quat(0.161996, 0.789985, -0.205376, 0.554528).normalized();
  EXPECT_LT(s[0].T_W_B.so3().angularDistance(q), 1e-12);
  EXPECT_TRUE(s[0].v_W.isApprox(Vec3(-0.002276, -0.009616, -0.005214)));
  EXPECT_TRUE(s[0].gyro_bias.isApprox(Vec3(-0.002153, 0.020744, 0.075806)));
  EXPECT_TRUE(s[0].accel_bias.isApprox(Vec3(-0.013337, 0.103464, 0.093086)));

  WriteFile(dir / "ov.csv",
            "#time(ns),px,py,pz,qw,qx,qy,qz,vx,vy,vz,bwx,bwy,bwz,bax,bay,baz\n"
            "1403715273262142976,1,2,3,1,0,0,0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9\n"
            "1403715273312142976,1,2,3,0,0,0,1\n");  // pose-only row
  const auto o = ReadGroundTruthCsv((dir / "ov.csv").string());
  ASSERT_EQ(o.size(), 2u);
  EXPECT_EQ(o[0].accel_bias, Vec3(0.7, 0.8, 0.9));
  EXPECT_EQ(o[1].v_W, Vec3::Zero());
  const Trajectory t = ToTrajectory(o);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].t, 1403715273312142976);
  EXPECT_NEAR(std::abs(t[1].T_W_B.so3().z()), 1.0, 1e-15);
}

TEST(TrajectoryIoRealData, ReadsEvalReferenceAndEurocGroundTruth) {
  DKVINS_REQUIRE_SHARED("data/eval_reference");
  DKVINS_REQUIRE_SHARED("data/euroc_groundtruth");
  const fs::path r = test::SharedDir() / "data" / "eval_reference";
  const fs::path g = test::SharedDir() / "data" / "euroc_groundtruth";
  Diagnostics diag;
  const Trajectory v102 = ReadTrajectoryAuto((r / "V102.txt").string(), &diag);
  EXPECT_EQ(v102.size(), 807u);
  EXPECT_TRUE(diag.Contains("4 duplicated timestamps")) << "README: 4 duplicated stamps";
  EXPECT_EQ(v102.front().t, 1403715529112143517);
  const auto gt = ReadGroundTruthCsv((r / "V102_groundtruth.csv").string());
  EXPECT_EQ(gt.size(), 16702u);
  EXPECT_EQ(ReadTrajectoryAuto((r / "V102_groundtruth.csv").string()).size(), 16702u);
  // The TUM export of the same ground truth agrees to the rounding of its 1e-5 s stamps.
  const Trajectory tum = ReadTrajectoryAuto((g / "V1_02_medium.txt").string());
  ASSERT_EQ(tum.size(), gt.size());
  for (size_t i = 0; i < tum.size(); i += 1000) {
    EXPECT_LE(std::abs(tum[i].t - gt[i].t), 5000);
    EXPECT_LT((tum[i].T_W_B.t() - gt[i].T_W_B.t()).norm(), 1e-5);
  }
  EXPECT_EQ(ReadTrajectoryAuto((r / "laptop_vio_stereo_MH_01.txt").string()).size(), 3682u);
  EXPECT_EQ(ReadTrajectoryAuto((g / "MH_01_easy.txt").string()).size(), 36382u);
  EXPECT_EQ(ReadGroundTruthCsv((g / "V1_01_easy.csv").string()).size(), 2895u);  // open_vins header variant
}

}  // namespace
}  // namespace dkvins::io
