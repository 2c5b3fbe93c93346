#include "map/live_mapper.h"

#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>

#include "core/elapsed.h"
#include "core/error.h"
#include "core/log.h"
#include "map/loop_deformation.h"

namespace dkvins::map {

namespace {

MapBuildOptions BuildOptions(const LiveMapOptions& o) {
  MapBuildOptions b;
  b.seed.grid_step = o.grid_step;
  b.seed.size_factor = o.seed_size;
  b.train.raster.dilation = o.dilation;
  b.sh_degree = o.sh_degree;
  b.train.raster.threads = o.threads;
  b.train.iterations = 1'000'000'000;  // open-ended: the mean's learning rate stays at its start
  b.train.densify_until = b.train.iterations;
  return b;
}

}  // namespace

bool LowerThisThreadPriority(const LiveMapOptions& o) {
  if (o.idle_priority) {
    sched_param p{};
    p.sched_priority = 0;
    if (sched_setscheduler(0, SCHED_IDLE, &p) == 0) return true;  // 0: the calling thread (Linux)
    spdlog::warn("map: SCHED_IDLE refused for the mapper thread; using nice {}", o.nice);
  }
  if (o.nice > 0) setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), o.nice);
  return false;
}

LiveMapper::LiveMapper(const LiveMapOptions& options, StereoRectifier rectifier, StereoLoader load)
    : o_(options), build_(BuildOptions(options)), rect_(std::move(rectifier)), load_(std::move(load)) {
  if (const std::string e = o_.Check(); !e.empty()) throw ConfigError("map: " + e);
  if (!load_) throw ConfigError("map: the live mapper needs a stereo image loader");
  frames_.reserve(o_.max_keyframes);
  views_.reserve(o_.max_keyframes);
  trainer_ = std::make_unique<Trainer>(&set_, &views_, o_.max_keyframes, o_.scene_extent_m, build_.train);
  thread_ = std::thread([this] { Run(); });
}

LiveMapper::~LiveMapper() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void LiveMapper::AddKeyframe(Timestamp t, const SE3& T_W_B) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) return;
    if (stats_.offered++ % o_.keyframe_stride != 0) return;
    if (static_cast<int>(queue_.size()) >= o_.queue_capacity ||
        stats_.queued >= o_.max_keyframes) {
      ++stats_.dropped;
      return;
    }
    queue_.push_back({t, T_W_B});
    ++stats_.queued;
  }
  wake_.notify_one();
}

bool LiveMapper::MapKeyframe(const Pending& p) {
  cv::Mat left, right;
  if (!load_(p.t, &left, &right) || left.empty() || right.empty()) return false;
  MapFrame f;
  f.t = p.t;
  f.T_W_C = p.T_W_B * rect_.T_B_C;
  RectifyPair(rect_, left, right, &f.left, &f.right);
  f.image = ImageFromMat(f.left);
  const int index = static_cast<int>(views_.size());
  set_.sh_degree = build_.sh_degree;
  const size_t seeded = SeedKeyframe(f, rect_.pinhole, rect_.baseline, index, build_, &set_);
  f.right.release();  // only seeding needs it
  set_.channels = f.image.channels;
  views_.push_back({MakeView(rect_.pinhole, f.T_W_C), f.image, index});
  frames_.push_back(std::move(f));
  trainer_->SyncWithSet();
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.mapped;
  stats_.seeded += seeded;
  return true;
}

int LiveMapper::PickView() {
  const int n = static_cast<int>(views_.size());
  const bool recent = std::uniform_int_distribution<int>(0, 1)(rng_) == 0;
  const int lo = recent ? std::max(0, n - o_.recent_keyframes) : 0;
  return std::uniform_int_distribution<int>(lo, n - 1)(rng_);
}

void LiveMapper::Run() {
  const bool idle = LowerThisThreadPriority(o_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.idle_scheduled = idle;
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    Pending next{};
    bool have = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (views_.empty()) wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (stop_) break;
      if (!queue_.empty()) {
        next = queue_.front();
        queue_.pop_front();
        have = true;
      }
    }
    try {
      if (have) {
        if (!MapKeyframe(next)) {
          std::lock_guard<std::mutex> lock(mutex_);
          ++stats_.not_loaded;
        }
        continue;
      }
      trainer_->Step(PickView());
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.iterations;
    } catch (const std::exception& e) {  // never take the run down: say it once and stop mapping
      spdlog::warn("map: the live mapper stopped: {}", e.what());
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      break;
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.seconds = SecondsSince(t0);
}

void LiveMapper::TrainFinal(Trainer* trainer, std::mt19937_64 rng) {
  std::uniform_int_distribution<int> any(0, static_cast<int>(views_.size()) - 1);
  for (int i = 0; i < o_.final_iterations; ++i) trainer->Step(any(rng));
}

std::vector<MapFrame> LiveMapper::LoopEvaluationFrames(const Trajectory& trajectory_loop) {
  std::vector<MapFrame> frames;  // candidates (held out) and the mapped keyframes, at the loop poses
  for (size_t i = 0; i < trajectory_loop.size(); i += 8) {
    const StampedPose& p = trajectory_loop[i];
    const auto it = std::lower_bound(frames_.begin(), frames_.end(), p.t - 1'000'000,
                                     [](const MapFrame& f, Timestamp t) { return f.t < t; });
    if (it != frames_.end() && std::llabs(it->t - p.t) <= 1'000'000) continue;  // trained on
    MapFrame f;
    f.t = p.t;
    f.T_W_C = p.T_W_B * rect_.T_B_C;
    f.held_out = true;
    frames.push_back(std::move(f));
  }
  for (const MapFrame& k : frames_) {
    MapFrame f;
    f.t = k.t;
    f.T_W_C = k.T_W_C;
    frames.push_back(std::move(f));
  }
  std::vector<MapFrame> out;
  for (int i : RevisitedHeldOut(frames)) {
    MapFrame f = frames[i];
    cv::Mat left, right;
    if (!load_(f.t, &left, &right) || left.empty() || right.empty()) continue;
    RectifyPair(rect_, left, right, &f.left, &f.right);
    f.image = ImageFromMat(f.left);
    f.left.release();
    f.right.release();
    out.push_back(std::move(f));
  }
  return out;
}

const GaussianSet& LiveMapper::Finish(const Trajectory& trajectory_loop) {
  std::deque<Pending> rest;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    rest.swap(queue_);
  }
  for (const Pending& p : rest)
    if (!MapKeyframe(p)) ++stats_.not_loaded;
  if (views_.empty()) return set_;
  if (trajectory_loop.empty())
    TrainFinal(trainer_.get(), rng_);
  else
    CorrectForLoopAndTrain(trajectory_loop);
  stats_.final_iterations = o_.final_iterations;
  return set_;
}

void LiveMapper::CorrectForLoopAndTrain(const Trajectory& trajectory_loop) {
  std::vector<SE3> old_poses, new_poses;
  std::vector<Timestamp> times;
  for (const MapFrame& f : frames_) {
    old_poses.push_back(f.T_W_C);
    times.push_back(f.t);
    const auto it = std::lower_bound(trajectory_loop.begin(), trajectory_loop.end(), f.t,
                                     [](const StampedPose& p, Timestamp t) { return p.t < t; });
    const bool found = it != trajectory_loop.end() && std::llabs(it->t - f.t) <= 1'000'000;
    new_poses.push_back(found ? it->T_W_B * rect_.T_B_C : f.T_W_C);
  }
  // Evaluation frames: at the loop poses; before the correction at the pose the map had for
  // them, the keyframes' world-frame correction interpolated in time undone.
  std::vector<MapFrame> eval = o_.loop_evaluation ? LoopEvaluationFrames(trajectory_loop) : std::vector<MapFrame>{};
  auto corrections = [&](const std::vector<SE3>& to) {
    std::vector<SE3> d;
    for (size_t k = 0; k < old_poses.size(); ++k) d.push_back(to[k] * old_poses[k].Inverse());
    return d;
  };
  std::vector<SE3> eval_before, eval_after;
  std::vector<int> which;
  const std::vector<SE3> loop_d = corrections(new_poses);
  for (size_t i = 0; i < eval.size(); ++i) {
    eval_before.push_back(InterpolateWorldCorrection(times, loop_d, eval[i].t).Inverse() * eval[i].T_W_C);
    which.push_back(static_cast<int>(i));
  }
  auto score = [&](const GaussianSet& set, const Trainer& t, const std::vector<SE3>& poses) {
    return Evaluate(set, eval, which, rect_.pinhole, times, t.exposures(), build_, &poses);
  };
  if (!eval.empty()) {
    stats_.loop_before = score(set_, *trainer_, eval_before);
    GaussianSet set_copy = set_;  // the control: the final iterations without the correction
    std::vector<TrainingView> views_copy = views_;
    Trainer control = *trainer_;
    control.Rebind(&set_copy, &views_copy);
    TrainFinal(&control, rng_);
    stats_.loop_control = score(set_copy, control, eval_before);
  }
  // The seeding rule: the live map moves from the odometry poses, where D_k is the loop's own
  // (smooth) correction (docs/map.md round 7).
  stats_.moved_by_loop = DeformWithKeyframes(old_poses, new_poses, &set_);
  for (size_t i = 0; i < views_.size(); ++i) {
    frames_[i].T_W_C = new_poses[i];
    views_[i].view = MakeView(rect_.pinhole, frames_[i].T_W_C);
  }
  const std::vector<SE3> moved = corrections(new_poses);
  for (size_t i = 0; i < eval.size(); ++i)
    eval_after.push_back(InterpolateWorldCorrection(times, moved, eval[i].t) * eval_before[i]);
  if (!eval.empty()) stats_.loop_deformed = score(set_, *trainer_, eval_after);
  TrainFinal(trainer_.get(), rng_);
  if (!eval.empty()) {
    stats_.loop_refined = score(set_, *trainer_, eval_after);
    spdlog::info("map: loop correction, {} revisited held-out frames: {:.2f} dB before, {:.2f} moved, {:.2f} after {} "
                 "iterations ({:.2f} with the same iterations and no correction)",
                 eval.size(), stats_.loop_before.psnr, stats_.loop_deformed.psnr, stats_.loop_refined.psnr,
                 o_.final_iterations, stats_.loop_control.psnr);
  }
}

LiveMapStats LiveMapper::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace dkvins::map
