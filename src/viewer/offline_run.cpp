#include "viewer/offline_run.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/log.h"
#include "eval/metrics.h"
#include "eval/trajectory_input.h"
#include "io/dataset_layout.h"
#include "io/trajectory_io.h"
#include "pipeline/frame_source.h"
#include "viewer/event_messages.h"

namespace dkvins::viewer {
namespace fs = std::filesystem;
namespace {

Trajectory ReadIfPresent(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec) ? io::ReadTumTrajectory(p.string()) : Trajectory{};
}

nlohmann::json ReadStats(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(p, ec)) return nlohmann::json::object();
  std::ifstream f(p);
  try {
    return nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw DataError(p.string() + ": not valid JSON (" + e.what() + ")");
  }
}

std::string GroundTruthOf(const std::string& dataset_dir) {
  if (dataset_dir.empty()) return "";
  const fs::path p = fs::path(dataset_dir) / "mav0/state_groundtruth_estimate0/data.csv";
  std::error_code ec;
  return fs::exists(p, ec) ? p.string() : "";
}

// Ground truth in the estimate's frame, and the ATE error of every associated pose.
void AddGroundTruth(const Trajectory& est, const std::string& gt_path, nlohmann::json* j) {
  const Trajectory gt = eval::ReadTrajectoryInput(gt_path, "--gt");
  eval::EvalOptions eo;
  eo.alignment = eval::Alignment::kSE3;
  const eval::AteResult ate = eval::ComputeAte(est, gt, eo);
  const SE3 to_est = ate.matched.alignment.T.Inverse();  // the alignment maps the estimate onto gt
  Trajectory gt_in_est;
  for (const auto& p : gt) gt_in_est.push_back({p.t, to_est * p.T_W_B});
  nlohmann::json errors = nlohmann::json::array();
  for (size_t k = 0; k < ate.errors.size() && k < ate.matched.est.size(); ++k)
    errors.push_back({ToSeconds(ate.matched.est[k].t), ate.errors[k]});
  (*j)["ground_truth"] = PositionsJson(gt_in_est);
  (*j)["ground_truth_path"] = gt_path;
  (*j)["errors"] = errors;
  (*j)["ate_rmse"] = ate.stats.rmse;
}

}  // namespace

std::shared_ptr<OfflineRun> OfflineRun::Load(const OfflineRunOptions& o) {
  const fs::path out(o.out_dir);
  std::error_code ec;
  if (!fs::is_directory(out, ec)) throw DataError(o.out_dir + ": not a folder (expected the --out folder of a run)");
  const Trajectory traj = ReadIfPresent(out / "trajectory.tum");
  if (traj.empty())
    throw DataError(o.out_dir + ": no trajectory.tum with poses: not the output folder of a `dkvins run`?");
  auto run = std::make_shared<OfflineRun>();
  nlohmann::json& j = run->json_;
  j["mode"] = "offline";
  j["out"] = o.out_dir;
  j["stats"] = ReadStats(out / "stats.json");
  j["notes"] = nlohmann::json::array();
  if (j["stats"].empty()) j["notes"].push_back("no stats.json: the run was killed before its end");
  j["trajectory"] = PositionsJson(traj);
  j["trajectory_loop"] = PositionsJson(ReadIfPresent(out / "trajectory_loop.tum"));
  j["keyframes"] = PositionsJson(ReadIfPresent(out / "keyframes.tum"));
  nlohmann::json loops = nlohmann::json::array();
  if (j["stats"].contains("loop"))
    for (const auto& l : j["stats"]["loop"].value("loops", nlohmann::json::array()))
      loops.push_back({ToSeconds(l.value("t_query", Timestamp{0})), ToSeconds(l.value("t_candidate", Timestamp{0})),
                       l.value("inliers", 0)});
  j["loops"] = loops;

  std::string dataset = o.dataset_dir;
  if (dataset.empty() && j["stats"].contains("run")) {
    const std::string d = j["stats"]["run"].value("dataset", "");
    if (!d.empty() && (fs::is_directory(fs::path(d) / "mav0", ec) || io::DetectDatasetLayout(d) == io::DatasetLayout::kUzhfpv))
      dataset = d;
  }
  if (!dataset.empty()) {
    run->dataset_.emplace(pipeline::OpenImageDataset(dataset));  // EuRoC, TUM-VI or UZH-FPV folder
    j["dataset"] = dataset;
  }
  // The dataset's own ground truth (EuRoC's state_groundtruth_estimate0, TUM-VI's mocap0, UZH-FPV's groundtruth.txt).
  const std::string gt = !o.gt_path.empty() ? o.gt_path
                         : run->dataset_        ? run->dataset_->ground_truth_path()
                                                : GroundTruthOf(dataset);
  if (!gt.empty()) {
    try {
      AddGroundTruth(traj, gt, &j);
    } catch (const DataError& e) {
      if (!o.gt_path.empty()) throw;  // asked for: an error; found by itself: a note
      j["notes"].push_back(std::string("ground truth not shown: ") + e.what());
    }
  }
  if (fs::exists(out / "map.ply", ec)) run->map_ply_ = (out / "map.ply").string();
  j["map_ply"] = !run->map_ply_.empty();
  j["images"] = run->dataset_.has_value();
  return run;
}

cv::Mat OfflineRun::ImageNear(Timestamp t, Timestamp* found) const {
  if (!dataset_ || dataset_->frames().empty()) return {};
  const auto& frames = dataset_->frames();
  auto it = std::lower_bound(frames.begin(), frames.end(), t,
                             [](const io::StereoFrameRef& f, Timestamp v) { return f.t < v; });
  if (it == frames.end() || (it != frames.begin() && t - (it - 1)->t < it->t - t)) --it;
  cv::Mat left;
  if (!dataset_->LoadImages(*it, &left, nullptr)) return {};
  if (found) *found = it->t;
  return left;
}

}  // namespace dkvins::viewer
