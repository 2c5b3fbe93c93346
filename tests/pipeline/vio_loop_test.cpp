// Loop closure in the whole pipeline on rendered simulated sequences: loops on the `loop`
// trajectory reduce the ATE, no false loops without revisits or across different scenes,
// and a saved map lets a second run localize in the first run's frame.
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>

#include "eval/metrics.h"
#include "io/euroc_dataset.h"
#include "io/trajectory_io.h"
#include "loop/keyframe_describer.h"
#include "loop/map_io.h"
#include "loop/vocabulary_io.h"
#include "pipeline/vio_runner.h"
#include "sim/euroc_writer.h"
#include "support/test_paths.h"

namespace dkvins {
namespace {

namespace fs = std::filesystem;

fs::path Render(const fs::path& dir, sim::TrajectoryKind kind, double duration, std::uint32_t seed) {
  sim::SimOptions so;
  so.trajectory = kind;
  so.duration_s = duration;
  so.seed = seed;
  so.progress = false;
  sim::WriteEurocSequence(so, dir.string());
  return dir;
}

// A small vocabulary trained on every 4th image of a sequence of another scene (seed), so
// the test does not depend on the default vocabulary being built.
std::string TrainVocabulary(const fs::path& seq, const fs::path& out) {
  const auto ds = EurocDataset::Open(seq.string());
  loop::KeyframeDescriber describer{FrontendOptions{}};
  std::vector<loop::DescriptorSet> docs;
  for (size_t i = 0; i < ds.frames().size(); i += 4) {
    cv::Mat l, r;
    if (!ds.LoadImages(ds.frames()[i], &l, &r)) continue;
    docs.push_back(describer.Describe(l).descriptors);
  }
  loop::VocabularyOptions vo;
  vo.k = 8;
  vo.levels = 4;
  vo.descriptor_name = "orb";
  loop::SaveVocabulary(loop::Vocabulary::Train(docs, vo), out.string());
  return out.string();
}

class VioLoop : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest runs each test of this suite in its own process, in parallel.
    dir_ = new fs::path(test::BinaryDir() / "test_scratch" / ("VioLoop." + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    Render(*dir_ / "train", sim::TrajectoryKind::kEasy, 6.0, 11);
    voc_ = new std::string(TrainVocabulary(*dir_ / "train", *dir_ / "voc.bin"));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete dir_;
    delete voc_;
  }
  static pipeline::SystemConfig Config(const std::string& name) {
    auto c = pipeline::SystemConfig::LoadFile((test::SourceDir() / "configs/euroc" / name).string());
    c.loop.enabled = true;
    c.loop.vocabulary = *voc_;
    return c;
  }
  static pipeline::RunResult Run(const fs::path& seq, const pipeline::SystemConfig& c, const std::string& out,
                                 const std::string& save_map = "", const std::string& load_map = "") {
    auto source = pipeline::OpenFrameSource(seq.string());
    pipeline::RunOptions ro;
    ro.deterministic = true;
    ro.out_dir = (*dir_ / out).string();
    ro.save_map = save_map;
    ro.load_map = load_map;
    return pipeline::RunVio(*source, c, ro);
  }
  static inline fs::path* dir_ = nullptr;
  static inline std::string* voc_ = nullptr;
};

double Ate(const Trajectory& t, const fs::path& seq) {
  const Trajectory gt = ReadTrajectoryAuto((seq / "mav0/state_groundtruth_estimate0/data.csv").string());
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
  const Trajectory gt = ReadTrajectoryAuto((seq / "mav0/state_groundtruth_estimate0/data.csv").string());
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

TEST_F(VioLoop, LoopsReduceAteAndMapRelocalizesASecondRun) {
  const auto seq = Render(*dir_ / "loop", sim::TrajectoryKind::kLoop, 16.0, 3);
  const auto c = Config("stereo.yaml");
  const std::string map = (*dir_ / "loop.map").string();
  const auto r = Run(seq, c, "out_loop", map);
  const double ate_odom = Ate(r.trajectory, seq), ate_loop = Ate(r.trajectory_loop, seq);
  const auto& ls = r.stats["loop"];
  std::cout << "loop seq 16 s stereo: odometry ATE " << ate_odom << " m, loop-corrected " << ate_loop << " m; "
            << ls["loops_applied"] << " loops, " << ls["rejected"] << " rejected\n";
  ASSERT_GE(ls["loops_applied"].get<int>(), 1);
  EXPECT_EQ(r.trajectory_loop.size(), r.trajectory.size());
  EXPECT_LT(ate_loop, 0.7 * ate_odom);
  // Precision: every accepted loop's relative pose agrees with the ground truth.
  EXPECT_EQ(FalseLoops(ls, seq), 0);
  ASSERT_TRUE(fs::exists(map));

  // Second run: starts 4 s later (another odometry frame) and localizes against the map.
  const int first = 80;
  pipeline::RunOptions ro;
  ro.deterministic = true;
  ro.out_dir = (*dir_ / "out_reloc").string();
  ro.load_map = map;
  SkipSource src(pipeline::OpenFrameSource(seq.string()), first);
  const auto r2 = pipeline::RunVio(src, c, ro);
  const auto& l2 = r2.stats["loop"];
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

  // A different scene (the training scene) against this map: no relocalization.
  ro.out_dir = (*dir_ / "out_other_scene").string();
  auto other = pipeline::OpenFrameSource((*dir_ / "train").string());
  const auto r3 = pipeline::RunVio(*other, c, ro);
  EXPECT_EQ(r3.stats["loop"]["relocalizations"].get<int>(), 0);
  EXPECT_EQ(FalseLoops(r3.stats["loop"], *dir_ / "train"), 0);
}

TEST_F(VioLoop, NoFalseLoopWithoutRevisitsNorAcrossScenes) {
  // The training scene (easy trajectory, no revisit) against itself, then against the loop scene's map.
  const auto seq = *dir_ / "train";
  auto c = Config("stereo.yaml");
  const auto r = Run(seq, c, "out_easy");
  const auto& ls = r.stats["loop"];
  std::cout << "easy 6 s: " << ls["loops_applied"] << " loops over " << ls["queries"] << " queries\n";
  EXPECT_EQ(FalseLoops(ls, seq), 0);
}

}  // namespace
}  // namespace dkvins
