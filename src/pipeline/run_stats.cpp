#include "pipeline/run_stats.h"

#include "core/sample_stats.h"
#include "pipeline/calibration_report.h"
#include "pipeline/stage_stats.h"

namespace dkvins::pipeline {
namespace {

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
  j["undescribed_keyframes"] = s.undescribed;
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

// Summaries of result.frame_timing: tracking over the tracked frames, the rest over every frame;
// per-frame total = tracking + estimator time of that frame.
nlohmann::json FrameTimingJson(const std::vector<FrameTiming>& frames, const backend::EstimatorStats& st) {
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
    total_ms.push_back(f.tracking_ms + f.estimator_ms);
  }
  nlohmann::json t = {{"tracking", ToJson(Summarize(tracked_ms))},
                      {"preintegration", ToJson(Summarize(st.preintegration_ms))},
                      {"optimization", ToJson(Summarize(st.optimization_ms))},
                      {"marginalization", ToJson(Summarize(st.marginalization_ms))},
                      {"estimator_per_frame", ToJson(Summarize(frame_ms))},
                      {"total_per_frame", ToJson(Summarize(total_ms))}};
  if (!st.state_covariance_ms.empty()) t["state_covariance"] = ToJson(Summarize(st.state_covariance_ms));
  if (split) {
    t["frontend_extract"] = ToJson(Summarize(extract_ms));
    t["frontend_match"] = ToJson(Summarize(match_ms));
    t["frontend_geometry"] = ToJson(Summarize(geometry_ms));
  }
  return t;
}

// How the run ended (pipeline/run_control.h).
void AddStop(const RunCounters& c, const RunControl& control, bool loop, nlohmann::json* j) {
  (*j)["interrupted"] = control.interrupted();
  (*j)["stop_reason"] = ToString(control.reason());
  if (control.signal()) (*j)["signal"] = SignalName(control.signal());
  if (c.last_frame_t) {
    (*j)["last_frame_t"] = ToSeconds(*c.last_frame_t);
    (*j)["last_frame_t_ns"] = *c.last_frame_t;
  }
  if (control.reason() != StopReason::kEndOfData) {
    // The reader stops first; frames already tracked are estimated, none is dropped.
    (*j)["stop"] = {{"queued_frames", "finished"}, {"queued_frames_finished", c.queued_at_stop}};
    if (loop) (*j)["stop"]["loop_keyframes_abandoned"] = c.loop_abandoned;
    if (loop) (*j)["stop"]["loop_finish_s"] = c.loop_finish_s;
  }
}

}  // namespace

nlohmann::json RunStatsJson(const RunResult& result, const RunCounters& c, const backend::EstimatorStats& st,
                            const RunControl& control, const loop::LoopCloser* closer, const SystemConfig& config,
                            const RunOptions& options) {
  double seq_s = 0;
  if (result.trajectory.size() >= 2) seq_s = ToSeconds(result.trajectory.back().t - result.trajectory.front().t);
  nlohmann::json j;
  j["mode"] = backend::ToString(config.estimator.mode);
  j["frames"] = c.frames;
  j["frames_skipped"] = c.frames_skipped;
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
  j["timing"] = FrameTimingJson(result.frame_timing, st);
  j["wall_time_s"] = c.wall_s;
  j["real_time_factor"] = c.wall_s > 0 ? seq_s / c.wall_s : 0.0;
  j["peak_memory_mib"] = PeakRssMiB();
  j["deterministic"] = options.deterministic;
  AddStop(c, control, closer != nullptr, &j);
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
  j["loop_enabled"] = closer != nullptr;
  if (closer) {
    j["loop"] = LoopStatsJson(closer->stats(), *closer);
    j["loop"]["frames_with_loop_estimate"] = result.trajectory_loop.size();
  }
  j["calibration"] = CalibrationJson(st.calibration);  // both back-ends fill it
  if (!options.run_info.is_null()) j["run"] = options.run_info;
  if (j.contains("run") && j["run"].contains("config")) {  // the echoed config: the scales this run used
    j["run"]["config"]["estimator"]["focal_px"] = config.estimator.focal_px;
    j["run"]["config"]["frontend"]["ransac_focal_px"] = config.frontend.ransac_focal_px;
  }
  return j;
}

}  // namespace dkvins::pipeline
