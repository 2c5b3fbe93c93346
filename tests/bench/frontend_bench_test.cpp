// Front-end benchmark on the real micro EuRoC slice and on a short rendered sequence with
// ground truth.
#include "frontend_bench.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <set>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/euroc_dataset.h"
#include "sim/euroc_writer.h"
#include "support/test_paths.h"

namespace dkvins::bench {
namespace {

namespace fs = std::filesystem;

FrontendBenchOptions MicroOptions() {
  FrontendBenchOptions o;
  o.dataset_dir = (test::SharedDir() / "data/euroc_v101_micro").string();
  o.frontends = {"klt", "nosuch"};
  o.degradations = sim::ParseDegradationList("blur=20,angle=90");
  o.max_frames = 12;
  return o;
}

TEST(FrontendBench, KltOnRealMicroSlice) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  const FrontendBenchReport r = RunFrontendBench(MicroOptions());
  EXPECT_EQ(r.num_frames, 12);
  EXPECT_TRUE(r.stereo);
  ASSERT_EQ(r.degradations, (std::vector<std::string>{"clean", "blur=20,angle=90"}));
  ASSERT_EQ(r.cells.size(), 4u);
  const FrontendBenchCell* clean = r.Find("klt", "clean");
  const FrontendBenchCell* blur = r.Find("klt", "blur=20,angle=90");
  ASSERT_TRUE(clean && blur);
  ASSERT_EQ(clean->error, "");
  ASSERT_EQ(blur->error, "");
  EXPECT_EQ(clean->frames, 12);
  EXPECT_GT(clean->features_per_frame, 100);  // max_features 150
  EXPECT_LE(clean->features_per_frame, 150);
  EXPECT_GT(clean->temporal_matches_per_frame, 0.7 * clean->features_per_frame);
  EXPECT_GT(clean->stereo_matches_per_frame, 30);
  // KLT gates stereo matches at 1 px (the same test), so the ratio is 1 by construction; the raw
  // distances must be real (non-zero) and well inside the gate.
  EXPECT_DOUBLE_EQ(clean->stereo_inlier_ratio, 1.0);
  EXPECT_GT(clean->stereo_epipolar_median_px, 0.01);
  EXPECT_LT(clean->stereo_epipolar_median_px, 0.5);
  EXPECT_LT(clean->stereo_epipolar_p90_px, 1.0);
  // The slice has (vicon2gt) ground truth: temporal matches agree with it.
  EXPECT_TRUE(clean->has_ground_truth);
  EXPECT_GT(clean->temporal_checked, 500);
  EXPECT_GT(clean->temporal_inlier_ratio, 0.9);
  EXPECT_GT(clean->repeatability, 0.8);
  EXPECT_LE(clean->repeatability, 1.0);
  EXPECT_GE(clean->track_length_median, 1.0);
  EXPECT_LE(clean->track_length_p90, 12.0);
  EXPECT_EQ(std::accumulate(clean->track_length_histogram.begin(), clean->track_length_histogram.end(), 0),
            clean->num_tracks);
  EXPECT_GT(clean->ms_median, 0.0);
  // A strong vertical blur costs stereo matches (measured: ~70 -> ~39 per frame).
  EXPECT_LT(blur->stereo_matches_per_frame, 0.8 * clean->stereo_matches_per_frame);

  for (const char* d : {"clean", "blur=20,angle=90"}) {
    const FrontendBenchCell* bad = r.Find("nosuch", d);
    ASSERT_TRUE(bad);
    EXPECT_NE(bad->error.find("nosuch"), std::string::npos) << bad->error;
  }

  // Report files: JSON parses back with every front-end x degradation, markdown names the error.
  const fs::path out = test::ScratchDir() / "report";
  WriteFrontendBenchReport(out.string(), r);
  std::ifstream in(out / "report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& c : j.at("cells")) seen.emplace(c.at("frontend"), c.at("degradation"));
  for (const char* f : {"klt", "nosuch"})
    for (const char* d : {"clean", "blur=20,angle=90"}) EXPECT_TRUE(seen.count({f, d})) << f << " " << d;
  for (const auto& c : j.at("cells")) {
    if (c.at("frontend") == "nosuch") EXPECT_TRUE(c.contains("error"));
    else EXPECT_NEAR(c.at("stereo_inlier_ratio").get<double>(), 1.0, 1e-12);
  }
  for (const auto& p : j.at("plots")) EXPECT_TRUE(fs::file_size(out / p.get<std::string>()) > 1000) << p;
  std::ifstream md_in(out / "report.md");
  const std::string md((std::istreambuf_iterator<char>(md_in)), std::istreambuf_iterator<char>());
  EXPECT_NE(md.find("| klt | `clean` |"), std::string::npos);
  EXPECT_NE(md.find("unknown tracker 'nosuch'"), std::string::npos);
}

TEST(FrontendBench, DeterministicAndDegradedSourceMatchesDegradeImage) {
  DKVINS_REQUIRE_SHARED("data/euroc_v101_micro");
  FrontendBenchOptions o = MicroOptions();
  o.frontends = {"klt"};
  o.degradations = sim::ParseDegradationList("gamma=2,gain=0.4,shot=1,read=2");
  o.max_frames = 5;
  const FrontendBenchReport a = RunFrontendBench(o), b = RunFrontendBench(o);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (size_t i = 0; i < a.cells.size(); ++i) {
    EXPECT_EQ(a.cells[i].features_per_frame, b.cells[i].features_per_frame);
    EXPECT_EQ(a.cells[i].stereo_epipolar_median_px, b.cells[i].stereo_epipolar_median_px);
    EXPECT_EQ(a.cells[i].track_length_histogram, b.cells[i].track_length_histogram);
  }
  // The VIO source degrades frame k of camera c exactly like the bench does.
  DegradedFrameSource src(o.dataset_dir, o.degradations[0]);
  const io::EurocDataset ds = io::EurocDataset::Open(o.dataset_dir);
  pipeline::FrameInput in;
  for (int k = 0; k < 2; ++k) {
    ASSERT_TRUE(src.Next(&in));
    cv::Mat l, rt;
    ASSERT_TRUE(ds.LoadImages(ds.frames()[k], &l, &rt));
    EXPECT_EQ(cv::norm(in.left, sim::DegradeImage(l, o.degradations[0], k, 0), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(in.right, sim::DegradeImage(rt, o.degradations[0], k, 1), cv::NORM_INF), 0.0);
  }
}

TEST(FrontendBench, GroundTruthTemporalInliersOnSimulatedSequence) {
  const fs::path dir = test::ScratchDir();
  sim::SimOptions so;
  so.trajectory = sim::TrajectoryKind::kEasy;
  so.duration_s = 1.0;
  so.static_s = 0.0;
  so.blend_s = 0.3;
  so.seed = 3;
  so.progress = false;
  sim::WriteEurocSequence(so, (dir / "seq").string());
  FrontendBenchOptions o;
  o.dataset_dir = (dir / "seq").string();
  const FrontendBenchReport r = RunFrontendBench(o);
  ASSERT_TRUE(r.has_ground_truth);
  const FrontendBenchCell* c = r.Find("klt", "clean");
  ASSERT_TRUE(c);
  ASSERT_EQ(c->error, "");
  std::cout << "sim klt: GT temporal inliers " << c->temporal_inlier_ratio << " of " << c->temporal_checked
            << ", median " << c->temporal_epipolar_median_px << " px\n";
  EXPECT_GT(c->temporal_checked, 1000);
  EXPECT_GT(c->temporal_inlier_ratio, 0.9);
  EXPECT_LT(c->temporal_epipolar_median_px, 0.3);
  // A wrong ground-truth pose (1 deg about x and y) must be detected: the ratio collapses.
  o.gt_relative_perturbation = SE3::Exp((Vec6() << 0, 0, 0, 0.0175, 0.0175, 0).finished());
  const FrontendBenchReport wrong = RunFrontendBench(o);
  const FrontendBenchCell* w = wrong.Find("klt", "clean");
  ASSERT_TRUE(w);
  std::cout << "with a 1 deg wrong pose: " << w->temporal_inlier_ratio << ", median " << w->temporal_epipolar_median_px
            << " px\n";
  EXPECT_LT(w->temporal_inlier_ratio, 0.5);
  EXPECT_GT(w->temporal_epipolar_median_px, 2.0);
  // The tracker output itself does not depend on the ground truth.
  EXPECT_EQ(w->features_per_frame, c->features_per_frame);
}

TEST(FrontendBench, BadOptionsAndDatasetGiveClearErrors) {
  FrontendBenchOptions o;
  o.dataset_dir = "/nonexistent/dkvins_bench";
  EXPECT_THROW(RunFrontendBench(o), DataError);
  o.frontends.clear();
  EXPECT_THROW(RunFrontendBench(o), ConfigError);
  o.frontends = {"klt"};
  o.max_frames = 0;
  EXPECT_THROW(RunFrontendBench(o), ConfigError);
  o.max_frames = -1;
  o.inlier_threshold_px = 0.0;
  EXPECT_THROW(RunFrontendBench(o), ConfigError);
}

}  // namespace
}  // namespace dkvins::bench
