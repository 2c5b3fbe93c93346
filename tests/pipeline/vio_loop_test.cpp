// Loop closure in the whole pipeline on rendered simulated sequences: loops on the `loop`
// trajectory reduce the ATE, no false loops without revisits or across different scenes,
// and a saved map lets a second run localize in the first run's frame.
//
// Cost: ctest runs every TEST_F in its own process (in parallel), and rendering plus the
// first VIO run dominate. Each expensive, deterministic product (the two rendered scenes, the
// vocabulary, the first run on the loop scene with its map) is therefore built once per test
// executable and shared through the build tree (test::SharedProduct, support/shared_product.h).

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>

#include "eval/metrics.h"
#include "io/euroc_dataset.h"
#include "io/trajectory_io.h"
#include "loop/keyframe_describer.h"
#include "loop/map_io.h"
#include "loop/vocabulary_io.h"
#include "pipeline/vio_runner.h"
#include "sim/euroc_writer.h"
#include "support/rendered_sequence.h"
#include "support/shared_product.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

namespace fs = std::filesystem;

// The loop scene: three laps of a figure eight (16 s: ~2.7 m/s; at 12 s, 3.3 m/s, tracking
// already fails). A second run of kSecondRunFrames frames starting kSecondRunFirstFrame frames
// later (another odometry frame) relocalizes against the first run's map.
constexpr double kLoopSeconds = 16.0;
constexpr int kSecondRunFirstFrame = 80;
constexpr int kSecondRunFrames = 60;
// The other scene (easy trajectory, no revisit): vocabulary training data, the no-revisit
// run and the "different scene" run against the loop scene's map.
constexpr double kOtherSeconds = 4.0;

// This executable's shared products (support/shared_product.h).
fs::path SharedProduct(const std::string& name, const std::function<void(const fs::path&)>& build) {
  return test::SharedProduct("VioLoop", name, build);
}

fs::path Render(const std::string& name, sim::TrajectoryKind kind, double duration, std::uint32_t seed) {
  sim::SimOptions so;
  so.trajectory = kind;
  so.duration_s = duration;
  so.seed = seed;
  return test::SharedRenderedSequence("VioLoop", name, so);
}
fs::path LoopScene() { return Render("loop_scene", sim::TrajectoryKind::kLoop, kLoopSeconds, 3); }
fs::path OtherScene() { return Render("other_scene", sim::TrajectoryKind::kEasy, kOtherSeconds, 11); }

// A small vocabulary trained on every 2nd image of the other scene, so the test does not
// depend on the default vocabulary being built.
std::string Vocabulary() {
  const fs::path seq = OtherScene();
  const fs::path dir = SharedProduct("vocabulary", [&](const fs::path& out) {
    const auto ds = io::EurocDataset::Open(seq.string());
    loop::KeyframeDescriber describer{frontend::FrontendOptions{}};
    std::vector<loop::DescriptorSet> docs;
    for (size_t i = 0; i < ds.frames().size(); i += 2) {
      cv::Mat l, r;
      if (!ds.LoadImages(ds.frames()[i], &l, &r)) continue;
      docs.push_back(describer.Describe(l).descriptors);
    }
    loop::VocabularyOptions vo;
    vo.k = 8;
    vo.levels = 4;
    vo.descriptor_name = "orb";
    loop::SaveVocabulary(loop::Vocabulary::Train(docs, vo), (out / "voc.bin").string());
  });
  return (dir / "voc.bin").string();
}

pipeline::SystemConfig Config(const std::string& name) {
  auto c = pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc" / name).string());
  c.loop.enabled = true;
  c.loop.vocabulary = Vocabulary();
  return c;
}

pipeline::RunResult RunLoopVio(pipeline::FrameSource& source, const pipeline::SystemConfig& c, const fs::path& out,
                               const std::string& load_map = "", const std::string& save_map = "",
                               int max_frames = -1) {
  pipeline::RunOptions ro;
  ro.max_frames = max_frames;
  ro.deterministic = true;
  ro.out_dir = out.string();
  ro.load_map = load_map;
  ro.save_map = save_map;
  fs::create_directories(out);
  return pipeline::RunVio(source, c, ro);
}

// The first run on the loop scene (stereo, loops on), its outputs and its saved map.
struct FirstRun {
  Trajectory trajectory, trajectory_loop;
  nlohmann::json stats;
  std::string map;
};
FirstRun LoopSceneRun() {
  const fs::path seq = LoopScene();
  const auto c = Config("stereo.yaml");
  const fs::path dir = SharedProduct("first_run", [&](const fs::path& out) {
    auto source = pipeline::OpenFrameSource(seq.string());
    RunLoopVio(*source, c, out, "", (out / "loop.map").string());
  });
  FirstRun r;
  r.trajectory = io::ReadTrajectoryAuto((dir / "trajectory.tum").string());
  r.trajectory_loop = io::ReadTrajectoryAuto((dir / "trajectory_loop.tum").string());
  std::ifstream in((dir / "stats.json").string());
  r.stats = nlohmann::json::parse(in);
  r.map = (dir / "loop.map").string();
  return r;
}

double Ate(const Trajectory& t, const fs::path& seq) {
  const Trajectory gt = io::ReadTrajectoryAuto((seq / "mav0/state_groundtruth_estimate0/data.csv").string());
  return eval::ComputeAte(t, gt, eval::EvalOptions{}).stats.rmse;
}

// Ground-truth pose at a timestamp (the simulator writes one per IMU sample).
SE3 GtAt(const Trajectory& gt, Timestamp t) {
  const auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const StampedPose& p, Timestamp v) { return p.t < v; });
  return (it == gt.end() ? gt.back() : *it).T_W_B;
}

// Accepted loops whose measured relative translation disagrees with the ground truth by more
// than 10 cm (false loops).
int FalseLoops(const nlohmann::json& loop_stats, const fs::path& seq) {
  const Trajectory gt = io::ReadTrajectoryAuto((seq / "mav0/state_groundtruth_estimate0/data.csv").string());
  int bad = 0;
  for (const auto& l : loop_stats["loops"]) {
    const SE3 rel = GtAt(gt, l["t_candidate"].get<Timestamp>()).Inverse() * GtAt(gt, l["t_query"].get<Timestamp>());
    const auto& m = l["t_candidate_query"];
    const Vec3 t(m[0].get<double>(), m[1].get<double>(), m[2].get<double>());
    if ((t - rel.t()).norm() > 0.1) ++bad;
  }
  return bad;
}

// Frames of another source from frame `first` on: a run that starts later in the sequence
// (its odometry frame differs from a run started at the beginning).
class SkipSource : public pipeline::FrameSource {
 public:
  SkipSource(std::unique_ptr<pipeline::FrameSource> s, int first) : s_(std::move(s)), first_(first) {}
  bool Next(pipeline::FrameInput* out) override {
    while (skipped_ < first_) {
      if (!s_->Next(out)) return false;
      ++skipped_;
    }
    return s_->Next(out);
  }
  int size() const override { return s_->size() - first_; }
  const std::vector<CameraCalibration>& cameras() const override { return s_->cameras(); }
  const ImuNoise& imu_noise() const override { return s_->imu_noise(); }
  bool has_imu() const override { return s_->has_imu(); }

 private:
  std::unique_ptr<pipeline::FrameSource> s_;
  int first_, skipped_ = 0;
};

TEST(VioLoop, LoopsReduceAteWithoutFalseLoops) {
  const auto seq = LoopScene();
  const auto r = LoopSceneRun();
  const double ate_odom = Ate(r.trajectory, seq), ate_loop = Ate(r.trajectory_loop, seq);
  const auto& ls = r.stats["loop"];  // read back from its stats.json
  std::cout << "loop seq " << kLoopSeconds << " s stereo: odometry ATE " << ate_odom << " m, loop-corrected "
            << ate_loop << " m; " << ls["loops_applied"] << " loops, " << ls["rejected"] << " rejected\n";
  ASSERT_GE(ls["loops_applied"].get<int>(), 1);
  EXPECT_EQ(r.trajectory_loop.size(), r.trajectory.size());
  EXPECT_LT(ate_loop, 0.7 * ate_odom);
  // Precision: every accepted loop's relative pose agrees with the ground truth.
  EXPECT_EQ(FalseLoops(ls, seq), 0);
}

// The same scene with the IMU (stereo_imu.yaml as shipped: the 4-DoF pose graph, yaw and
// position only, since roll and pitch are observable from gravity). The odometry drifts less
// than without the IMU, so the loops have less to correct; they must still close, lower the
// ATE and agree with the ground truth.
TEST(VioLoop, StereoImuLoopsReduceAteOnTheFourDofGraphWithoutFalseLoops) {
  const auto seq = LoopScene();
  auto c = Config("stereo_imu.yaml");
  ASSERT_EQ(c.loop.mode, loop::PoseGraphMode::k4Dof);
  auto source = pipeline::OpenFrameSource(seq.string());
  const auto r = RunLoopVio(*source, c, test::ScratchDir() / "out");
  const nlohmann::json ls = pipeline::ToJson(r.stats)["loop"];
  const double ate_odom = Ate(r.trajectory, seq), ate_loop = Ate(r.trajectory_loop, seq);
  std::cout << "loop seq " << kLoopSeconds << " s stereo_imu: odometry ATE " << ate_odom << " m, loop-corrected "
            << ate_loop << " m; " << ls["loops_applied"] << " loops, " << ls["rejected"] << " rejected\n";
  ASSERT_GE(ls["loops_applied"].get<int>(), 1);
  EXPECT_EQ(r.trajectory_loop.size(), r.trajectory.size());
  EXPECT_LT(ate_loop, 0.85 * ate_odom);  // measured: 8.2 -> 5.4 mm (0.67x), 32 loops
  EXPECT_EQ(FalseLoops(ls, seq), 0);
}

TEST(VioLoop, SavedMapRelocalizesASecondRunWithin1sAnd5cm) {
  const auto seq = LoopScene();
  const auto r = LoopSceneRun();
  ASSERT_TRUE(fs::exists(r.map));
  // Second run: starts 4 s later (another odometry frame) and localizes against the map.
  SkipSource src(pipeline::OpenFrameSource(seq.string()), kSecondRunFirstFrame);
  const auto r2 = RunLoopVio(src, Config("stereo.yaml"), test::ScratchDir() / "out", r.map, "", kSecondRunFrames);
  const nlohmann::json l2 = pipeline::ToJson(r2.stats)["loop"];
  ASSERT_GE(l2["relocalizations"].get<int>(), 1);
  const double t_link = ToSeconds(l2["first_map_link_t"].get<Timestamp>() - r2.trajectory.front().t);
  std::cout << "second run: relocalized after " << t_link << " s of data; " << r2.trajectory_loop.size() << "/"
            << r2.trajectory.size() << " poses in the map frame\n";
  EXPECT_LE(t_link, 1.0);
  // Poses in the map frame agree with the first run's loop-corrected poses at the same times.
  std::map<Timestamp, SE3> first_run;
  for (const auto& p : r.trajectory_loop) first_run[p.t] = p.T_W_B;
  std::vector<double> err;
  for (const auto& p : r2.trajectory_loop)
    if (first_run.count(p.t)) err.push_back((first_run[p.t].t() - p.T_W_B.t()).norm());
  ASSERT_GT(err.size(), r2.trajectory.size() / 2);
  std::sort(err.begin(), err.end());
  std::cout << "second run vs first: median " << err[err.size() / 2] << " m, max " << err.back() << " m\n";
  EXPECT_LT(err[err.size() * 95 / 100], 0.05);
}

TEST(VioLoop, SavedMapDoesNotRelocalizeInAnotherScene) {
  const auto other_seq = OtherScene();
  const auto r = LoopSceneRun();
  auto other = pipeline::OpenFrameSource(other_seq.string());
  const auto r3 = RunLoopVio(*other, Config("stereo.yaml"), test::ScratchDir() / "out", r.map);
  const nlohmann::json l3 = pipeline::ToJson(r3.stats)["loop"];
  EXPECT_EQ(l3["relocalizations"].get<int>(), 0);
  EXPECT_EQ(FalseLoops(l3, other_seq), 0);
}

TEST(VioLoop, NoFalseLoopWithoutRevisits) {
  // The other scene (easy trajectory, no revisit) on its own. The exclusion of recent keyframes
  // is shortened from the configs' 5 s to 1 s: on this short sequence most queries then get
  // candidates (places seen 1-4 s earlier, partly overlapping), and every accepted loop must
  // still agree with the ground truth.
  const auto seq = OtherScene();
  auto c = Config("stereo.yaml");
  c.loop.exclude_recent_s = 1.0;
  c.loop.detector.exclude_recent = 5;
  auto source = pipeline::OpenFrameSource(seq.string());
  const auto r = RunLoopVio(*source, c, test::ScratchDir() / "out");
  const nlohmann::json ls = pipeline::ToJson(r.stats)["loop"];  // as stats.json has it
  std::cout << "easy " << kOtherSeconds << " s: " << ls["loops_applied"] << " loops, " << ls["candidates"]
            << " candidates over " << ls["queries"] << " queries\n";
  EXPECT_GT(ls["candidates"].get<int>(), 0);  // the check is not vacuous
  EXPECT_EQ(FalseLoops(ls, seq), 0);
}

}  // namespace
}  // namespace dkvins::pipeline
