// The JSON the page reads (web/viewer.js), one place for its shapes:
//   trajectories  [[t_s, x, y, z], ...]                 (body position in the world)
//   pose          [x, y, z, qw, qx, qy, qz]
//   features      [[u, v, track_length, stereo 0/1], ...] (raw left pixels)
//   loops         [[t_query_s, t_candidate_s, inliers], ...]
// Live deltas go out as server-sent events: `frame`, `trajectory` ({from, points}), `window`,
// `stats` and `finished` (see LiveDelta).
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "viewer/live_state.h"

namespace dkvins::viewer {

nlohmann::json PositionsJson(const Trajectory& trajectory);
nlohmann::json PoseJson(const SE3& T);
nlohmann::json StatsJson(const pipeline::ObservedStats& stats);
nlohmann::json WindowJson(const pipeline::ObservedWindow& window);

// One SSE block ("event: NAME\ndata: JSON\n\n") per part of the delta.
std::string FormatSseEvents(const LiveDelta& delta, const ClientCursor& cursor);
std::string SseEvent(const std::string& name, const nlohmann::json& data);

}  // namespace dkvins::viewer
