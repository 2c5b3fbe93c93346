#include "viewer/event_messages.h"

namespace dkvins::viewer {

nlohmann::json PositionsJson(const Trajectory& trajectory) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : trajectory) {
    const Vec3 t = p.T_W_B.t();
    a.push_back({ToSeconds(p.t), t.x(), t.y(), t.z()});
  }
  return a;
}

nlohmann::json PoseJson(const SE3& T) {
  const Quat& q = T.so3();
  return {T.t().x(), T.t().y(), T.t().z(), q.w(), q.x(), q.y(), q.z()};
}

nlohmann::json StatsJson(const pipeline::ObservedStats& s) {
  return {{"frames", s.frames}, {"keyframes", s.keyframes}, {"resets", s.resets},
          {"loops", s.loops},   {"fps", s.fps},             {"stage_ms", s.stage_ms}};
}

nlohmann::json WindowJson(const pipeline::ObservedWindow& w) {
  nlohmann::json landmarks = nlohmann::json::array();
  for (const auto& p : w.landmarks) landmarks.push_back({p.x(), p.y(), p.z()});
  nlohmann::json loops = nlohmann::json::array();
  for (const auto& l : w.loops) loops.push_back({ToSeconds(l.t_query), ToSeconds(l.t_candidate), l.inliers});
  return {{"landmarks", landmarks},
          {"keyframes", PositionsJson(w.keyframes)},
          {"corrected_keyframes", PositionsJson(w.corrected_keyframes)},
          {"loops", loops}};
}

std::string SseEvent(const std::string& name, const nlohmann::json& data) {
  return "event: " + name + "\ndata: " + data.dump() + "\n\n";
}

std::string FormatSseEvents(const LiveDelta& d, const ClientCursor& cursor) {
  std::string out;
  if (!d.trajectory.empty())
    out += SseEvent("trajectory", {{"from", d.trajectory_from}, {"points", PositionsJson(d.trajectory)}});
  if (d.frame) {
    nlohmann::json features = nlohmann::json::array();
    for (const auto& f : d.frame->features) features.push_back({f.u, f.v, f.track_length, f.stereo ? 1 : 0});
    out += SseEvent("frame", {{"t", ToSeconds(d.frame->t)},
                              {"index", d.frame->index},
                              {"version", d.frame_version},
                              {"pose", d.frame->T_W_B ? PoseJson(*d.frame->T_W_B) : nlohmann::json()},
                              {"image", {{"width", d.image_width}, {"height", d.image_height}}},
                              {"features", features},
                              {"dropped", cursor.frames_dropped}});
  }
  if (d.window) out += SseEvent("window", WindowJson(*d.window));
  if (d.stats) out += SseEvent("stats", StatsJson(*d.stats));
  if (d.finished_trajectory_loop)
    out += SseEvent("finished", {{"trajectory_loop", PositionsJson(*d.finished_trajectory_loop)},
                                 {"trajectory_length", cursor.trajectory_sent}});
  return out;
}

}  // namespace dkvins::viewer
