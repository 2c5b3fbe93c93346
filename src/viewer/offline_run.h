// A finished run for `dkvins view OUT`: the files of OUT (trajectory.tum, trajectory_loop.tum,
// keyframes.tum, stats.json, map.ply) and, when found, the ground truth and the dataset's images.
//   ground truth: --gt FILE, else DATASET/mav0/state_groundtruth_estimate0/data.csv when present
//   dataset:      --dataset DIR, else stats.json's run.dataset when that folder exists
// The ground truth is drawn in the estimate's frame (SE3 alignment of the estimate onto it,
// inverted), and every associated pose carries its ATE error, for the colouring.
#pragma once
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "io/euroc_dataset.h"

namespace dkvins::viewer {

struct OfflineRunOptions {
  std::string out_dir;
  std::string dataset_dir;  // "" : from stats.json
  std::string gt_path;      // "" : from the dataset
};

class OfflineRun {
 public:
  // DataError naming the folder or file when OUT is not a finished or streamed run.
  static std::shared_ptr<OfflineRun> Load(const OfflineRunOptions& options);

  // {"mode": "offline", "out", "trajectory", "trajectory_loop", "keyframes", "ground_truth",
  //  "errors": [[t, m], ...], "ate_rmse", "loops", "stats", "map_ply", "images", "notes": [...]}
  const nlohmann::json& json() const { return json_; }
  const std::string& map_ply() const { return map_ply_; }  // "" when there is none
  bool has_images() const { return dataset_.has_value(); }
  // The left image nearest to t (found: its stamp); empty without a dataset.
  cv::Mat ImageNear(Timestamp t, Timestamp* found) const;

 private:
  nlohmann::json json_;
  std::string map_ply_;
  std::optional<io::EurocDataset> dataset_;
};

}  // namespace dkvins::viewer
