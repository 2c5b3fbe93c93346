#include "pipeline/live_map_observer.h"

#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "map/ply.h"
#include "pipeline/frame_source.h"

namespace dkvins::pipeline {

LiveMapObserver::LiveMapObserver(const map::LiveMapOptions& options, const std::string& dataset)
    : dataset_(OpenImageDataset(dataset)) {
  if (!dataset_.is_stereo())
    throw DataError(dataset + ": map.enabled needs a stereo pair (cam0 and cam1) to seed the map");
  map::StereoRectifier rect = map::MakeStereoRectifier(dataset_.cameras()[0], dataset_.cameras()[1], options.scale);
  // The loader runs on the mapper's thread; the dataset's frame list is read-only after Open.
  auto load = [this](Timestamp t, cv::Mat* left, cv::Mat* right) {
    const auto& frames = dataset_.frames();
    auto it = std::lower_bound(frames.begin(), frames.end(), t - 1'000'000,
                               [](const io::StereoFrameRef& f, Timestamp v) { return f.t < v; });
    if (it == frames.end() || std::llabs(it->t - t) > 1'000'000 || !it->has_right) return false;
    return dataset_.LoadImages(*it, left, right);
  };
  mapper_ = std::make_unique<map::LiveMapper>(options, std::move(rect), load);
}

void LiveMapObserver::OnWindow(const ObservedWindow& window) {
  for (const StampedPose& k : window.keyframes) {
    if (k.t <= newest_) continue;
    mapper_->AddKeyframe(k.t, k.T_W_B);
    newest_ = k.t;
  }
}

void LiveMapObserver::Finish(const std::string& out_dir) {
  const map::GaussianSet& set = mapper_->Finish(trajectory_loop_);
  const map::LiveMapStats s = mapper_->stats();
  if (out_dir.empty()) return;
  map::WritePly((std::filesystem::path(out_dir) / "map.ply").string(), set);
  nlohmann::json j = {{"gaussians", set.size()},
                            {"keyframes_offered", s.offered},
                            {"keyframes_queued", s.queued},
                            {"keyframes_dropped", s.dropped},
                            {"keyframes_mapped", s.mapped},
                            {"keyframes_not_loaded", s.not_loaded},
                            {"seeded", s.seeded},
                            {"iterations_during_run", s.iterations},
                            {"iterations_after_run", s.final_iterations},
                            {"moved_by_loop_correction", s.moved_by_loop},
                            {"mapper_thread_seconds", s.seconds},
                            {"mapper_sched_idle", s.idle_scheduled}};
  if (s.loop_before.frames > 0) {  // map.loop_evaluation
    auto m = [](const map::ImageMetrics& x) { return nlohmann::json{{"psnr_db", x.psnr}, {"ssim", x.ssim}}; };
    j["held_out_revisited"] = {{"frames", s.loop_before.frames},
                               {"before_loop_correction", m(s.loop_before)},
                               {"moved", m(s.loop_deformed)},
                               {"after_loop_correction", m(s.loop_refined)},
                               {"control_without_correction", m(s.loop_control)}};
  }
  WriteFileAtomically((std::filesystem::path(out_dir) / "map_live.json").string(), j.dump(2) + "\n");
  spdlog::info("map: {} Gaussians from {} keyframes ({} dropped), {} steps during the run + {} after -> {}/map.ply",
               set.size(), s.mapped, s.dropped, s.iterations, s.final_iterations, out_dir);
}

FanoutObserver::FanoutObserver(std::vector<RunObserver*> observers) {
  for (RunObserver* o : observers)
    if (o) observers_.push_back(o);
}
void FanoutObserver::OnFrame(const ObservedFrame& f) {
  for (RunObserver* o : observers_) o->OnFrame(f);
}
void FanoutObserver::OnWindow(const ObservedWindow& w) {
  for (RunObserver* o : observers_) o->OnWindow(w);
}
void FanoutObserver::OnStats(const ObservedStats& s) {
  for (RunObserver* o : observers_) o->OnStats(s);
}
void FanoutObserver::OnFinished(const Trajectory& t) {
  for (RunObserver* o : observers_) o->OnFinished(t);
}

}  // namespace dkvins::pipeline
