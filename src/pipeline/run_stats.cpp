#include "pipeline/run_stats.h"

#include "core/sample_stats.h"
#include "pipeline/calibration_report.h"
#include "pipeline/vio_runner.h"

namespace dkvins::pipeline {
namespace {

RunTiming SummarizeFrames(const std::vector<FrameTiming>& frames, const backend::EstimatorStats& st) {
  std::vector<double> tracked_ms, frame_ms, total_ms, extract_ms, match_ms, geometry_ms;
  bool split = false;  // the front-end reports its stages (matching front-ends)
  for (const FrameTiming& f : frames) {
    if (f.tracked) {
      tracked_ms.push_back(f.tracking_ms);
      extract_ms.push_back(f.frontend.extract_ms);
      match_ms.push_back(f.frontend.match_ms);
      geometry_ms.push_back(f.frontend.geometry_ms);
      split = split || f.frontend.extract_ms > 0.0;
    }
    frame_ms.push_back(f.estimator_ms);
    // Per frame processed: a skipped or dropped frame (--realtime behind) only buffers its IMU,
    // and its ~0 ms would pull the median down by the share of such frames.
    if (f.tracked) total_ms.push_back(f.tracking_ms + f.estimator_ms);
  }
  RunTiming t;
  t.tracking = Summarize(tracked_ms);
  t.preintegration = Summarize(st.preintegration_ms);
  t.optimization = Summarize(st.optimization_ms);
  t.marginalization = Summarize(st.marginalization_ms);
  t.estimator_per_frame = Summarize(frame_ms);
  t.total_per_frame = Summarize(total_ms);
  if (!st.state_covariance_ms.empty()) t.state_covariance = Summarize(st.state_covariance_ms);
  if (split) {
    t.frontend_extract = Summarize(extract_ms);
    t.frontend_match = Summarize(match_ms);
    t.frontend_geometry = Summarize(geometry_ms);
  }
  return t;
}

nlohmann::json LoopStatsJson(const RunStats& r) {
  const loop::LoopStats& s = *r.loop;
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
  j["undescribed_keyframes"] = s.undescribed;
  if (r.first_map_link_t) j["first_map_link_t"] = *r.first_map_link_t;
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
  j["frames_with_loop_estimate"] = r.frames_with_loop_estimate;
  return j;
}

nlohmann::json TimingJson(const RunTiming& t) {
  nlohmann::json j = {{"tracking", ToJson(t.tracking)},
                      {"preintegration", ToJson(t.preintegration)},
                      {"optimization", ToJson(t.optimization)},
                      {"marginalization", ToJson(t.marginalization)},
                      {"estimator_per_frame", ToJson(t.estimator_per_frame)},
                      {"total_per_frame", ToJson(t.total_per_frame)}};
  if (t.state_covariance) j["state_covariance"] = ToJson(*t.state_covariance);
  if (t.frontend_extract) {
    j["frontend_extract"] = ToJson(*t.frontend_extract);
    j["frontend_match"] = ToJson(*t.frontend_match);
    j["frontend_geometry"] = ToJson(*t.frontend_geometry);
  }
  return j;
}

// How the run ended (pipeline/run_control.h).
void AddStop(const RunStats& r, nlohmann::json* j) {
  const RunCounters& c = r.counters;
  (*j)["interrupted"] = r.interrupted;
  (*j)["stop_reason"] = ToString(r.stop_reason);
  if (r.signal) (*j)["signal"] = SignalName(r.signal);
  if (c.last_frame_t) {
    (*j)["last_frame_t"] = ToSeconds(*c.last_frame_t);
    (*j)["last_frame_t_ns"] = *c.last_frame_t;
  }
  if (r.stop_reason != StopReason::kEndOfData) {
    // The reader stops first; frames already tracked are estimated, none is dropped.
    (*j)["stop"] = {{"queued_frames", "finished"}, {"queued_frames_finished", c.queued_at_stop}};
    if (r.loop) (*j)["stop"]["loop_keyframes_abandoned"] = c.loop_abandoned;
    if (r.loop) (*j)["stop"]["loop_finish_s"] = c.loop_finish_s;
  }
}

}  // namespace

RunStats MakeRunStats(const RunResult& result, const RunCounters& c, const backend::EstimatorStats& st,
                      const RunControl& control, const loop::LoopCloser* closer, const SystemConfig& config,
                      const RunOptions& options) {
  RunStats r;
  r.mode = backend::ToString(config.estimator.mode);
  r.counters = c;
  r.frames_with_estimate = static_cast<int>(result.trajectory.size());
  r.keyframes = static_cast<int>(result.keyframes.size());
  r.estimator = st;
  r.timing = SummarizeFrames(result.frame_timing, st);
  double seq_s = 0;
  if (result.trajectory.size() >= 2) seq_s = ToSeconds(result.trajectory.back().t - result.trajectory.front().t);
  r.real_time_factor = c.wall_s > 0 ? seq_s / c.wall_s : 0.0;
  r.peak_memory_mib = PeakRssMiB();
  r.deterministic = options.deterministic;
  r.interrupted = control.interrupted();
  r.stop_reason = control.reason();
  r.signal = control.signal();
  if (closer) {
    r.loop = closer->stats();
    r.first_map_link_t = closer->first_map_link();
    r.frames_with_loop_estimate = static_cast<int>(result.trajectory_loop.size());
  }
  r.run_info = options.run_info;
  if (r.run_info.is_object() && r.run_info.contains("config")) {  // the echoed config: the scales this run used
    r.run_info["config"]["estimator"]["focal_px"] = config.estimator.focal_px;
    r.run_info["config"]["frontend"]["ransac_focal_px"] = config.frontend.ransac_focal_px;
  }
  return r;
}

nlohmann::json ToJson(const RunStats& r) {
  const RunCounters& c = r.counters;
  const backend::EstimatorStats& st = r.estimator;
  nlohmann::json j;
  j["mode"] = r.mode;
  j["frames"] = c.frames;
  j["frames_skipped"] = c.frames_skipped;
  j["frames_with_estimate"] = r.frames_with_estimate;
  j["keyframes"] = r.keyframes;
  j["resets"] = st.resets;
  j["reset_reasons"] = st.reset_reasons;
  j["initializations"] = st.initializations;
  j["init_method"] = st.init_method;
  j["ceres_iterations"] = st.ceres_iterations;
  j["static_frames"] = st.static_frames;
  j["dynamic_init_attempts"] = st.dynamic_init_attempts;
  if (!st.last_init_failure.empty()) j["last_init_failure"] = st.last_init_failure;
  j["timing"] = TimingJson(r.timing);
  j["wall_time_s"] = c.wall_s;
  j["real_time_factor"] = r.real_time_factor;
  j["peak_memory_mib"] = r.peak_memory_mib;
  j["deterministic"] = r.deterministic;
  AddStop(r, &j);
  j["trajectory_streamed"] = c.streamed;
  if (c.streamed) {
    double sum_ms = 0;
    for (const double v : c.stream_ms) sum_ms += v;
    j["timing"]["stream_write"] = ToJson(Summarize(c.stream_ms));
    j["stream_write_total_s"] = sum_ms / 1e3;
  }
  if (c.realtime_rate > 0)
    j["realtime"] = {{"rate", c.realtime_rate},
                     {"frames_dropped", c.realtime_dropped},
                     {"latency", ToJson(Summarize(c.latency_ms))}};
  j["loop_enabled"] = r.loop.has_value();
  if (r.loop) j["loop"] = LoopStatsJson(r);
  j["calibration"] = CalibrationJson(st.calibration);  // both back-ends fill it
  if (!r.run_info.is_null()) j["run"] = r.run_info;
  return j;
}

}  // namespace dkvins::pipeline
