#include "core/sample_stats.h"
#include "pipeline/vio_runner.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include <opencv2/core/utility.hpp>

#include "core/atomic_file.h"
#include "backend/estimator.h"
#include "filter/make_estimator.h"
#include "core/elapsed.h"
#include "core/bounded_queue.h"
#include "core/error.h"
#include "core/log.h"
#include "frontend/feature_velocity.h"
#include "frontend/tracker.h"
#include "io/trajectory_io.h"
#include "io/tum_stream_writer.h"
#include "loop/loop_closer.h"
#include "loop/map_io.h"
#include "pipeline/calibration_report.h"
#include "pipeline/calibration_scales.h"
#include "pipeline/progress.h"
#include "pipeline/realtime_pacer.h"
#include "pipeline/run_control.h"
#include "pipeline/gyro_prediction.h"
#include "pipeline/observer_feed.h"
#include "pipeline/stage_stats.h"

namespace dkvins::pipeline {
namespace {

struct TrackedInput {
  FeatureFrame features;
  ImuSamples imu;
  cv::Mat left;  // kept for loop closure (keyframe descriptors) and the run observer
  std::shared_ptr<const ExtractedFeatures> left_features;  // the tracker's, for loop closure
  bool valid = true;
  bool tracked = false;    // the front-end ran on this frame (not skipped, not dropped)
  double tracking_ms = 0;  // its time (0 when not tracked)
};

// What loop closure needs of a frame that may still become a keyframe.
struct KeyframeImage {
  cv::Mat image;
  std::shared_ptr<const ExtractedFeatures> features;
};

nlohmann::json LoopStatsJson(const loop::LoopStats& s, const loop::LoopCloser& closer) {
  nlohmann::json j;
  j["keyframes"] = s.keyframes;
  j["map_keyframes"] = s.map_keyframes;
  j["queries"] = s.queries;
  j["candidates"] = s.candidates;
  j["verified"] = s.verified;
  j["rejected"] = s.rejected;
  j["loops_applied"] = s.loops_applied;
  j["relocalizations"] = s.relocalizations;
  j["described_from_frontend"] = s.described_from_frontend;
  if (auto t = closer.first_map_link()) j["first_map_link_t"] = *t;
  nlohmann::json loops = nlohmann::json::array();
  for (const auto& l : s.loops)
    loops.push_back({{"query", l.query}, {"candidate", l.candidate}, {"t_query", l.t_query}, {"t_candidate", l.t_candidate},
                      {"score", l.score}, {"inliers", l.inliers}, {"epipolar_inliers", l.epipolar_inliers},
                      {"t_candidate_query", {l.T_candidate_query.t().x(), l.T_candidate_query.t().y(), l.T_candidate_query.t().z()}}});
  j["loops"] = loops;
  j["rejection_reasons"] = s.rejection_reasons;
  j["timing"] = {{"describe", ToJson(Summarize(s.describe_ms))},
                 {"query", ToJson(Summarize(s.query_ms))},
                 {"verify", ToJson(Summarize(s.verify_ms))},
                 {"pose_graph", ToJson(Summarize(s.pose_graph_ms))}};
  return j;
}


// The files a run writes at its end: removed when a run starts, so that a run killed before its
// end never leaves an older run's stats.json (the mark of a finished run) beside its poses.
void RemoveFinalOutputs(const std::string& dir) {
  for (const char* name : {"stats.json", "keyframes.tum", "trajectory_loop.tum", "calibration.yaml"}) {
    std::error_code ec;
    std::filesystem::remove(std::filesystem::path(dir) / name, ec);
  }
}

}  // namespace

RunResult RunVio(FrameSource& source, const SystemConfig& config_in, const RunOptions& options) {
  SystemConfig config = config_in;
  if (options.deterministic) {
    config.estimator.max_solver_time_s = 1e6;  // iteration-bounded only: no timing dependence
    config.estimator.num_threads = 1;
    // OpenCV's pool (ORB/SIFT/AKAZE, resizing) and LibTorch's intra-op threads: one each.
    cv::setNumThreads(1);
    if (config.frontend.learned.threads == 0) config.frontend.learned.threads = 1;
  }
  if (!options.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.out_dir, ec);
    if (ec || !std::filesystem::is_directory(options.out_dir))
      throw DataError(options.out_dir + ": cannot create output directory" + (ec ? ": " + ec.message() : ""));
  }
  const auto& cams = source.cameras();
  // Pixel scales the config leaves to the calibration (calibration_scales.h).
  if (const std::string set = ApplyCalibrationScales(&config, cams); !set.empty()) spdlog::info("{}", set);
  if (backend::UsesImu(config.estimator.mode) && !source.has_imu())
    throw ConfigError("mode " + backend::ToString(config.estimator.mode) + " needs IMU data, the dataset has none");
  if (backend::UsesStereo(config.estimator.mode) && cams.size() < 2)
    throw ConfigError("mode " + backend::ToString(config.estimator.mode) + " needs two cameras, the dataset has " +
                      std::to_string(cams.size()));

  std::unique_ptr<Tracker> tracker;
  const auto estimator_ptr = filter::MakeVioEstimator(config.estimator, config.msckf, cams, source.imu_noise());
  backend::VioEstimator& estimator = *estimator_ptr;
  // Loop closure: needs images (keyframe descriptors) and a vocabulary.
  std::unique_ptr<loop::LoopCloser> closer;
  if (config.loop.enabled && dynamic_cast<const FeatureFrameSource*>(&source)) {
    spdlog::warn("loop closure off: the input is feature tracks, it has no images to describe keyframes with");
    config.loop.enabled = false;
  }
  if (config.loop.enabled) {
    if (auto voc = loop::LoadLoopVocabulary(&config.loop)) {
      closer = std::make_unique<loop::LoopCloser>(config.loop, cams[0], config.frontend, voc, options.deterministic);
      estimator.EnableKeyframeData(true);
    }
  }
  // The observer (viewer) shows the window's landmarks, which only the keyframe data carries.
  if (options.observer) estimator.EnableKeyframeData(true);
  if (!options.load_map.empty()) {
    if (!closer) throw ConfigError("--load-map needs loop closure (loop.enabled: true and a vocabulary)");
    closer->LoadMap(loop::LoadMap(options.load_map));
  }
  if (!options.save_map.empty() && !closer)
    throw ConfigError("--save-map needs loop closure (loop.enabled: true and a vocabulary)");
  std::map<Timestamp, KeyframeImage> keyframe_images;  // frames that may still become keyframes
  // Hands a keyframe that left the window (or is flushed at the end) to loop closure, with its
  // image and front-end features when they were kept.
  auto add_keyframe = [&](const backend::KeyframeData& kd, Timestamp now) {
    const auto it = keyframe_images.find(kd.CameraStamp());
    if (it == keyframe_images.end()) closer->AddKeyframe(kd, cv::Mat(), now);
    else closer->AddKeyframe(kd, it->second.image, now, it->second.features);
  };
  int skipped = 0;
  RunControl control(options.stop, options.max_frames);
  int frames_read = 0;
  std::unique_ptr<RealtimePacer> pacer;  // --realtime: frames at the dataset clock, drops when behind
  if (options.realtime_rate > 0) {
    if (options.deterministic) throw ConfigError("--realtime drops frames by wall time: it cannot be --deterministic");
    pacer = std::make_unique<RealtimePacer>(options.realtime_rate);
  }
  int realtime_dropped = 0;
  std::vector<double> latency_ms;  // --realtime: frame due -> pose out
  // Gyro hint for the tracker: camera rotation since the last tracked frame.
  std::optional<GyroRotationPredictor> gyro;
  if (config.frontend.gyro_prediction && backend::UsesImu(config.estimator.mode)) gyro.emplace(cams[0].T_B_C);

  FeatureVelocity velocity;  // fills the features' image-plane velocities, whatever the source
  auto produce = [&](TrackedInput* out) -> bool {
    FrameInput in;
    *out = TrackedInput();  // deterministic runs reuse one TrackedInput: no field of the last frame stays
    if (control.StopBeforeRead(frames_read) || !source.Next(&in)) return false;
    ++frames_read;
    if (control.StopAt(in.t)) return false;
    const bool admitted = !pacer || pacer->Admit(in.t, options.stop.token);  // waits until the frame is due
    const auto t0 = std::chrono::steady_clock::now();
    if (gyro) gyro->AddImu(in.imu);
    out->features.t = in.t;  // also for skipped and dropped frames (timing, last_frame_t)
    out->imu = std::move(in.imu);
    out->valid = !in.skip;
    if (!admitted) {
      out->valid = false;  // behind: dropped, its IMU goes on to the next frame
      ++realtime_dropped;
      return true;
    }
    if (in.skip) {
      ++skipped;
      return true;
    }
    if (in.has_images) {
      if (closer || options.observer) out->left = in.left;
      if (!tracker)
        tracker = MakeTracker(config.frontend, cams[0], cams.size() > 1 && backend::UsesStereo(config.estimator.mode)
                                                            ? &cams[1]
                                                            : nullptr);
      try {
        if (gyro)
          if (const auto R = gyro->Predict(in.t)) tracker->SetPredictedRotation(*R);
        out->features = tracker->Track(in.t, in.left, backend::UsesStereo(config.estimator.mode) ? in.right : cv::Mat());
        if (closer && config.loop.describer.reuse_frontend_features) out->left_features = tracker->LastLeftFeatures();
        if (gyro) gyro->FrameTracked(in.t);
      } catch (const DataError& e) {
        spdlog::warn("frame {}: {}; frame skipped", in.t, e.what());
        out->valid = false;
        ++skipped;
      }
    } else {
      out->features = std::move(in.features);
    }
    out->features.t = in.t;  // a feature source's frame replaced it
    if (out->valid) velocity.Fill(&out->features);  // image-plane velocities (online time offset)
    out->tracked = out->valid;
    out->tracking_ms = out->tracked ? MsSince(t0) : 0.0;
    return true;
  };

  RunResult result;
  // trajectory.tum grows pose by pose while the run goes (see the header comment).
  std::unique_ptr<TumStreamWriter> stream;
  std::vector<double> stream_ms;  // time of each streamed write (its cost, reported in stats.json)
  if (!options.out_dir.empty()) {
    RemoveFinalOutputs(options.out_dir);
    // Deterministic runs are single-threaded: sync inline rather than start a thread (see the header).
    if (options.stream_trajectory)
      stream = std::make_unique<TumStreamWriter>(
          options.out_dir + "/trajectory.tum", 1.0,
          options.deterministic ? TumStreamWriter::SyncMode::kInline : TumStreamWriter::SyncMode::kBackground);
  }
  ImuSamples pending_imu;  // IMU of skipped frames is carried to the next valid one
  int done = 0;
  Timestamp last_frame_t = 0;
  bool any_frame = false;
  const int total = options.max_frames > 0 ? std::min(options.max_frames, source.size()) : source.size();
  std::unique_ptr<ProgressReporter> progress;
  if (options.progress) progress = std::make_unique<ProgressReporter>(total, "frames");
  ObserverFeed feed(options.observer);
  auto consume = [&](TrackedInput& in) {
    const auto t0 = std::chrono::steady_clock::now();
    pending_imu.insert(pending_imu.end(), in.imu.begin(), in.imu.end());
    if (in.valid) {
      estimator.ProcessFrame(in.features, pending_imu);
      pending_imu.clear();
      if (auto p = estimator.LatestPose()) {
        result.trajectory.push_back(*p);
        if (stream) {
          const auto s0 = std::chrono::steady_clock::now();
          stream->Add(*p);
          stream_ms.push_back(MsSince(s0));
        }
        if (pacer)
          latency_ms.push_back(
              MsSince(pacer->Due(in.features.t)));
      }
      for (const auto& k : estimator.TakeFinishedKeyframes()) result.keyframes.push_back(k);
      if (!closer && options.observer) estimator.TakeFinishedKeyframeData();  // only the window's are shown
      if (closer) {
        if (!in.left.empty()) keyframe_images[in.features.t] = KeyframeImage{in.left, in.left_features};
        for (const auto& kd : estimator.TakeFinishedKeyframeData()) {
          add_keyframe(kd, in.features.t);
        }
        // Only frames still in the window can become keyframes later: keep exactly those (a
        // count cap dropped the images of window keyframes while a static start filled the map
        // with frames that never became keyframes). Before initialization the window is not
        // known: keep the newest window_size + 2.
        const auto window = estimator.WindowKeyframes();
        if (!window.empty()) {
          std::set<Timestamp> in_window;
          for (const auto& k : window) in_window.insert(k.t);
          for (auto it = keyframe_images.begin(); it != keyframe_images.end();)
            it = in_window.count(estimator.ImuClockStamp(it->first)) ? std::next(it) : keyframe_images.erase(it);
        } else {
          while (static_cast<int>(keyframe_images.size()) > config.estimator.window_size + 2)
            keyframe_images.erase(keyframe_images.begin());
        }
      }
    }
    // Recorded in the consumer, both times of the same frame together (skipped frames included).
    result.frame_timing.push_back({in.features.t, in.tracked, in.tracking_ms, MsSince(t0), in.features.timing});
    if (in.valid) feed.Frame(in.features, in.left, estimator, closer.get(), in.tracking_ms, result.frame_timing.back().estimator_ms);
    ++done;
    last_frame_t = in.features.t;
    any_frame = true;
    if (progress) progress->Update(done);
  };

  const auto wall0 = std::chrono::steady_clock::now();
  control.Start();
  int queued_at_stop = 0;  // frames tracked but not yet estimated when the reader stopped
  if (options.deterministic) {
    TrackedInput in;
    while (produce(&in)) consume(in);
  } else {
    BoundedQueue<TrackedInput> queue(config.queue_capacity);
    std::exception_ptr producer_error;
    std::thread producer([&] {
      try {
        TrackedInput in;
        while (produce(&in)) {
          if (!queue.Push(std::move(in))) break;
          in = TrackedInput();
        }
        queued_at_stop = static_cast<int>(queue.Size());
      } catch (...) {
        producer_error = std::current_exception();
      }
      queue.Close();
    });
    try {
      while (auto in = queue.Pop()) consume(*in);
    } catch (...) {
      queue.Close();
      producer.join();
      throw;
    }
    producer.join();
    if (producer_error) std::rethrow_exception(producer_error);
  }
  const double wall_s = SecondsSince(wall0);
  if (progress) progress->Finish(done);
  const bool interrupted = control.interrupted();
  if (interrupted)
    spdlog::warn("run stopped ({}{}) after {} frames{}; writing the outputs", ToString(control.reason()),
                 control.signal() ? ", " + SignalName(control.signal()) : std::string(), done,
                 any_frame ? ", last frame t=" + FormatNsAsSeconds(last_frame_t) + " s" : std::string());
  for (const auto& k : estimator.WindowKeyframes()) result.keyframes.push_back(k);
  int loop_abandoned = 0;
  double loop_finish_s = 0;
  if (closer) {
    const auto f0 = std::chrono::steady_clock::now();
    if (interrupted) {
      // Bounded stop: finish the keyframe in hand, drop the backlog and the window's keyframes.
      loop_abandoned = closer->AbandonQueued() + static_cast<int>(estimator.WindowKeyframeData().size());
    } else {
      const Timestamp last = result.trajectory.empty() ? 0 : result.trajectory.back().t;
      for (const auto& kd : estimator.WindowKeyframeData()) {
        add_keyframe(kd, last);
      }
      closer->Finish();
    }
    loop_finish_s = SecondsSince(f0);
    result.trajectory_loop = closer->CorrectTrajectory(result.trajectory);
  }
  feed.Finished(result.trajectory_loop);

  // Per-frame total = tracking + estimator time of that frame.
  // Summaries of result.frame_timing: tracking over the tracked frames, the rest over every frame.
  std::vector<double> tracked_ms, frame_ms, total_ms, extract_ms, match_ms, geometry_ms;
  bool split = false;  // the front-end reports its stages (matching front-ends)
  for (const FrameTiming& f : result.frame_timing) {
    if (f.tracked) {
      tracked_ms.push_back(f.tracking_ms);
      extract_ms.push_back(f.frontend.extract_ms);
      match_ms.push_back(f.frontend.match_ms);
      geometry_ms.push_back(f.frontend.geometry_ms);
      split = split || f.frontend.extract_ms > 0.0;
    }
    frame_ms.push_back(f.estimator_ms);
    total_ms.push_back(f.tracking_ms + f.estimator_ms);
  }
  const auto& st = estimator.stats();
  double seq_s = 0;
  if (result.trajectory.size() >= 2) seq_s = ToSeconds(result.trajectory.back().t - result.trajectory.front().t);
  nlohmann::json j;
  j["mode"] = backend::ToString(config.estimator.mode);
  j["frames"] = done;
  j["frames_skipped"] = skipped;
  j["frames_with_estimate"] = result.trajectory.size();
  j["keyframes"] = result.keyframes.size();
  j["resets"] = st.resets;
  j["reset_reasons"] = st.reset_reasons;
  j["initializations"] = st.initializations;
  j["init_method"] = st.init_method;
  j["ceres_iterations"] = st.ceres_iterations;
  j["static_frames"] = st.static_frames;
  j["dynamic_init_attempts"] = st.dynamic_init_attempts;
  if (!st.last_init_failure.empty()) j["last_init_failure"] = st.last_init_failure;
  j["timing"] = {{"tracking", ToJson(Summarize(tracked_ms))},
                 {"preintegration", ToJson(Summarize(st.preintegration_ms))},
                 {"optimization", ToJson(Summarize(st.optimization_ms))},
                 {"marginalization", ToJson(Summarize(st.marginalization_ms))},
                 {"estimator_per_frame", ToJson(Summarize(frame_ms))},
                 {"total_per_frame", ToJson(Summarize(total_ms))}};
  if (split) {
    j["timing"]["frontend_extract"] = ToJson(Summarize(extract_ms));
    j["timing"]["frontend_match"] = ToJson(Summarize(match_ms));
    j["timing"]["frontend_geometry"] = ToJson(Summarize(geometry_ms));
  }
  j["wall_time_s"] = wall_s;
  j["real_time_factor"] = wall_s > 0 ? seq_s / wall_s : 0.0;
  j["peak_memory_mib"] = PeakRssMiB();
  j["deterministic"] = options.deterministic;
  // How the run ended (pipeline/run_control.h).
  j["interrupted"] = interrupted;
  j["stop_reason"] = ToString(control.reason());
  if (control.signal()) j["signal"] = SignalName(control.signal());
  if (any_frame) {
    j["last_frame_t"] = ToSeconds(last_frame_t);
    j["last_frame_t_ns"] = last_frame_t;
  }
  if (control.reason() != StopReason::kEndOfData) {
    // The reader stops first; frames already tracked are estimated, none is dropped.
    j["stop"] = {{"queued_frames", "finished"}, {"queued_frames_finished", queued_at_stop}};
    if (closer) j["stop"]["loop_keyframes_abandoned"] = loop_abandoned;
    if (closer) j["stop"]["loop_finish_s"] = loop_finish_s;
  }
  j["trajectory_streamed"] = stream != nullptr;
  if (stream) {
    double sum_ms = 0;
    for (const double v : stream_ms) sum_ms += v;
    j["timing"]["stream_write"] = ToJson(Summarize(stream_ms));
    j["stream_write_total_s"] = sum_ms / 1e3;
  }
  if (pacer)
    j["realtime"] = {{"rate", pacer->rate()},
                     {"frames_dropped", realtime_dropped},
                     {"latency", ToJson(Summarize(latency_ms))}};
  j["loop_enabled"] = closer != nullptr;
  if (closer) {
    j["loop"] = LoopStatsJson(closer->stats(), *closer);
    j["loop"]["frames_with_loop_estimate"] = result.trajectory_loop.size();
    j["peak_memory_mib"] = PeakRssMiB();
  }
  j["calibration"] = CalibrationJson(st.calibration);  // both back-ends fill it
  if (!options.run_info.is_null()) j["run"] = options.run_info;
  if (j.contains("run") && j["run"].contains("config")) {  // the echoed config: the scales this run used
    j["run"]["config"]["estimator"]["focal_px"] = config.estimator.focal_px;
    j["run"]["config"]["frontend"]["ransac_focal_px"] = config.frontend.ransac_focal_px;
  }
  result.stats = j;

  if (!options.out_dir.empty()) {
    const std::string dir = options.out_dir;
    if (stream) stream->Close();
    // Rewritten atomically over the streamed file: the same content, and complete by construction.
    WriteTumTrajectory(dir + "/trajectory.tum", result.trajectory);
    WriteTumTrajectory(dir + "/keyframes.tum", result.keyframes);
    if (closer) WriteTumTrajectory(dir + "/trajectory_loop.tum", result.trajectory_loop);
    WriteFileAtomically(dir + "/calibration.yaml", CalibrationYaml(st.calibration));
    WriteFileAtomically(dir + "/stats.json", j.dump(2) + "\n");
  }
  if (closer && !options.save_map.empty()) loop::SaveMap(closer->ExportMap(), options.save_map);
  return result;
}

}  // namespace dkvins::pipeline
