// What a run records about itself in stats.json ("run"): command line, resolved config, dataset
// and its layout, front-end, build version and commit, core count.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "pipeline/system_config.h"

namespace dkvins::app {

// "euroc_asl" (images), "rosbag" (a .bag file), "feature_sim" (`dkvins sim --features-only`), "feature_track_csv" (EqVIO log);
// the same rules as pipeline::OpenFrameSource.
std::string DetectDatasetLayout(const std::string& path);

// The YAML of `config` as JSON (numbers and booleans typed).
nlohmann::json ConfigToJson(const pipeline::SystemConfig& config);

// "klt", "orb", "aliked t16 + nn", "xfeat + lightglue", ...
std::string FrontendName(const pipeline::SystemConfig& config);

nlohmann::json MakeRunInfo(const std::string& config_path, const pipeline::SystemConfig& config,
                           const std::string& dataset);

}  // namespace dkvins::app
