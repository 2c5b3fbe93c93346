#include "pipeline/vio_runner.h"

#include <chrono>
#include <filesystem>
#include <thread>

#include <opencv2/core/utility.hpp>

#include "core/atomic_file.h"
#include "core/bounded_queue.h"
#include "core/elapsed.h"
#include "core/error.h"
#include "core/log.h"
#include "filter/make_estimator.h"
#include "io/trajectory_io.h"
#include "io/tum_stream_writer.h"
#include "loop/map_io.h"
#include "pipeline/calibration_report.h"
#include "pipeline/calibration_scales.h"
#include "pipeline/frame_stages.h"
#include "pipeline/prefetching_frame_source.h"
#include "pipeline/run_stats.h"

namespace dkvins::pipeline {
namespace {

// Frames read ahead of the tracker in threaded runs: one is enough to overlap decoding with
// tracking, a second absorbs a slow read (2 x 1.4 MB of decoded EuRoC stereo images).
constexpr int kPrefetchFrames = 2;

// The config the run uses: deterministic overrides, the pixel scales the config leaves to the
// calibration (calibration_scales.h), and the checks against what the data has.
SystemConfig EffectiveConfig(const FrameSource& source, const SystemConfig& in, const RunOptions& options) {
  SystemConfig config = in;
  if (options.deterministic) {
    config.estimator.max_solver_time_s = 1e6;  // iteration-bounded only: no timing dependence
    config.estimator.num_threads = 1;
    // OpenCV's pool (ORB/SIFT/AKAZE, resizing) and LibTorch's intra-op threads: one each.
    cv::setNumThreads(1);
    if (config.frontend.learned.threads == 0) config.frontend.learned.threads = 1;
  }
  if (options.realtime_rate > 0 && options.deterministic)
    throw ConfigError("--realtime drops frames by wall time: it cannot be --deterministic");
  const auto& cams = source.cameras();
  if (const std::string set = ApplyCalibrationScales(&config, cams); !set.empty()) spdlog::info("{}", set);
  if (backend::UsesImu(config.estimator.mode) && !source.has_imu())
    throw ConfigError("mode " + backend::ToString(config.estimator.mode) + " needs IMU data, the dataset has none");
  if (backend::UsesStereo(config.estimator.mode) && cams.size() < 2)
    throw ConfigError("mode " + backend::ToString(config.estimator.mode) + " needs two cameras, the dataset has " +
                      std::to_string(cams.size()));
  if (config.loop.enabled && dynamic_cast<const FeatureFrameSource*>(&source)) {
    spdlog::warn("loop closure off: the input is feature tracks, it has no images to describe keyframes with");
    config.loop.enabled = false;
  }
  return config;
}

void MakeOutputDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw DataError(dir + ": cannot create output directory" + (ec ? ": " + ec.message() : ""));
}

// Loop closure (null when off or without a vocabulary), with --load-map applied.
std::unique_ptr<loop::LoopCloser> MakeLoopCloser(const FrameSource& source, SystemConfig* config,
                                                 const RunOptions& options, backend::VioEstimator& estimator) {
  std::unique_ptr<loop::LoopCloser> closer;
  if (config->loop.enabled)
    if (auto voc = loop::LoadLoopVocabulary(&config->loop)) {
      closer = std::make_unique<loop::LoopCloser>(config->loop, source.cameras()[0], config->frontend, voc,
                                                  options.deterministic);
      estimator.EnableKeyframeData(true);
    }
  const char* needs = "needs loop closure (loop.enabled: true and a vocabulary)";
  if (!options.load_map.empty()) {
    if (!closer) throw ConfigError(std::string("--load-map ") + needs);
    closer->LoadMap(loop::LoadMap(options.load_map));
  }
  if (!options.save_map.empty() && !closer) throw ConfigError(std::string("--save-map ") + needs);
  return closer;
}

// The files a run writes at its end: removed when a run starts, so that a run killed before its
// end never leaves an older run's stats.json (the mark of a finished run) beside its poses.
void RemoveFinalOutputs(const std::string& dir) {
  for (const char* name :
       {"stats.json", "keyframes.tum", "trajectory_loop.tum", "calibration.yaml", "state.csv", "landmarks.ply"}) {
    std::error_code ec;
    std::filesystem::remove(std::filesystem::path(dir) / name, ec);
  }
}

// Producer -> consumer, in this thread (deterministic) or in two threads joined by a bounded
// queue. Returns the frames still queued when the producer stopped.
int DriveFrames(FrameProducer& producer, FrameConsumer& consumer, bool threaded, int queue_capacity) {
  if (!threaded) {
    TrackedInput in;
    while (producer.Next(&in)) consumer.Consume(in);
    return 0;
  }
  int queued_at_stop = 0;
  BoundedQueue<TrackedInput> queue(queue_capacity);
  std::exception_ptr producer_error;
  std::thread thread([&] {
    try {
      TrackedInput in;
      while (producer.Next(&in)) {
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
    while (auto in = queue.Pop()) consumer.Consume(*in);
  } catch (...) {
    queue.Close();
    thread.join();
    throw;
  }
  thread.join();
  if (producer_error) std::rethrow_exception(producer_error);
  return queued_at_stop;
}

void WriteFinalOutputs(const std::string& dir, const RunResult& result, const backend::EstimatorStats& st, bool loop,
                       const OutputOptions& output) {
  // Rewritten atomically over the streamed file: the same content, and complete by construction.
  io::WriteTumTrajectory(dir + "/trajectory.tum", result.trajectory);
  io::WriteTumTrajectory(dir + "/keyframes.tum", result.keyframes);
  if (loop) io::WriteTumTrajectory(dir + "/trajectory_loop.tum", result.trajectory_loop);
  if (output.state_csv) io::WriteStateCsv(dir + "/state.csv", result.states);
  if (output.landmarks_ply) io::WriteLandmarkPly(dir + "/landmarks.ply", result.landmarks);
  WriteFileAtomically(dir + "/calibration.yaml", CalibrationYaml(st.calibration));
  WriteFileAtomically(dir + "/stats.json", ToJson(result.stats).dump(2) + "\n");
}

}  // namespace

RunResult RunVio(FrameSource& source, const SystemConfig& config_in, const RunOptions& options) {
  SystemConfig config = EffectiveConfig(source, config_in, options);
  if (!options.out_dir.empty()) MakeOutputDir(options.out_dir);
  const auto estimator_ptr =
      filter::MakeVioEstimator(config.estimator, config.msckf, source.cameras(), source.imu_noise());
  backend::VioEstimator& estimator = *estimator_ptr;
  const std::unique_ptr<loop::LoopCloser> closer = MakeLoopCloser(source, &config, options, estimator);
  // The observer (viewer) shows the window's landmarks, which only the keyframe data carries.
  if (options.observer) estimator.EnableKeyframeData(true);
  if (config.output.landmarks_ply) estimator.EnableKeyframeData(true);
  if (config.output.state_csv) estimator.EnableStateCovariance(true);

  RunControl control(options.stop, options.max_frames);
  std::unique_ptr<RealtimePacer> pacer;  // --realtime: frames at the dataset clock, drops when behind
  if (options.realtime_rate > 0) pacer = std::make_unique<RealtimePacer>(options.realtime_rate);
  // trajectory.tum grows pose by pose while the run goes (see the header comment).
  std::unique_ptr<io::TumStreamWriter> stream;
  if (!options.out_dir.empty()) {
    RemoveFinalOutputs(options.out_dir);
    // Deterministic runs are single-threaded: sync inline rather than start a thread (see the header).
    if (options.stream_trajectory)
      stream = std::make_unique<io::TumStreamWriter>(
          options.out_dir + "/trajectory.tum", 1.0,
          options.deterministic ? io::TumStreamWriter::SyncMode::kInline : io::TumStreamWriter::SyncMode::kBackground);
  }
  std::unique_ptr<ProgressReporter> progress;
  if (options.progress)
    progress = std::make_unique<ProgressReporter>(
        options.max_frames > 0 ? std::min(options.max_frames, source.size()) : source.size(), "frames");

  RunResult result;
  // Threaded runs read (decode) the frames ahead in a thread of their own.
  std::unique_ptr<PrefetchingFrameSource> prefetch;
  if (!options.deterministic) prefetch = std::make_unique<PrefetchingFrameSource>(source, kPrefetchFrames);
  FrameProducer producer(prefetch ? *prefetch : source, config, control, pacer.get(), options.stop.token,
                         closer || options.observer || config.output.landmarks_ply,
                         closer && config.loop.describer.reuse_frontend_features);
  FrameConsumer consumer(estimator, closer.get(), config.estimator.window_size, options.observer, stream.get(),
                         pacer.get(), progress.get(), &result);
  LandmarkMap landmarks;
  consumer.CollectOutputs(config.output.state_csv, config.output.landmarks_ply ? &landmarks : nullptr);
  const auto wall0 = std::chrono::steady_clock::now();
  control.Start();
  RunCounters counters;
  counters.queued_at_stop = DriveFrames(producer, consumer, !options.deterministic, config.queue_capacity);
  counters.wall_s = SecondsSince(wall0);
  if (progress) progress->Finish(consumer.frames_done());
  const bool interrupted = control.interrupted();
  if (interrupted)
    spdlog::warn("run stopped ({}{}) after {} frames{}; writing the outputs", ToString(control.reason()),
                 control.signal() ? ", " + SignalName(control.signal()) : std::string(), consumer.frames_done(),
                 consumer.last_frame_t() ? ", last frame t=" + io::FormatNsAsSeconds(*consumer.last_frame_t()) + " s"
                                         : std::string());
  consumer.Finish(interrupted);
  result.landmarks = landmarks.Points();

  counters.frames = consumer.frames_done();
  counters.frames_skipped = producer.skipped();
  counters.last_frame_t = consumer.last_frame_t();
  counters.streamed = stream != nullptr;
  counters.stream_ms = consumer.stream_ms();
  counters.realtime_rate = options.realtime_rate;
  counters.realtime_dropped = producer.realtime_dropped();
  counters.latency_ms = consumer.latency_ms();
  counters.loop_abandoned = consumer.loop_abandoned();
  counters.loop_finish_s = consumer.loop_finish_s();
  result.stats = MakeRunStats(result, counters, estimator.stats(), control, closer.get(), config, options);
  if (!options.out_dir.empty()) {
    if (stream) stream->Close();
    WriteFinalOutputs(options.out_dir, result, estimator.stats(), closer != nullptr, config.output);
  }
  if (closer && !options.save_map.empty()) loop::SaveMap(closer->ExportMap(), options.save_map);
  return result;
}

}  // namespace dkvins::pipeline
