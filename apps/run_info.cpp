#include "run_info.h"

#include <filesystem>
#include <thread>

#include <yaml-cpp/yaml.h>

#include "build_info.h"
#include "command_registry.h"
#include "io/dataset_layout.h"

namespace dkvins::app {
namespace fs = std::filesystem;

std::string DetectDatasetLayout(const std::string& path) { return io::ToString(io::DetectDatasetLayout(path)); }

namespace {
nlohmann::json YamlToJson(const YAML::Node& n) {
  if (n.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& kv : n) j[kv.first.as<std::string>()] = YamlToJson(kv.second);
    return j;
  }
  if (n.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& e : n) j.push_back(YamlToJson(e));
    return j;
  }
  if (!n.IsScalar()) return nullptr;
  const std::string s = n.Scalar();
  if (s == "true" || s == "false") return s == "true";
  try {
    size_t used = 0;
    const long long i = std::stoll(s, &used);
    if (used == s.size()) return i;
    const double d = std::stod(s, &used);
    if (used == s.size()) return d;
  } catch (const std::exception&) {
  }
  return s;
}
}  // namespace

nlohmann::json ConfigToJson(const pipeline::SystemConfig& config) {
  YAML::Node n;
  config.Save(n);
  // Round-trip through text: Save writes typed values, the emitter gives their canonical text.
  return YamlToJson(YAML::Load(YAML::Dump(n)));
}

std::string FrontendName(const pipeline::SystemConfig& config) {
  const auto& f = config.frontend;
  if (f.tracker == "aliked" || f.tracker == "xfeat" || f.tracker == "disk") {
    std::string s = f.tracker;
    if (!f.learned.variant.empty()) s += " " + f.learned.variant;
    return s + " + " + f.learned.matcher;
  }
  return f.tracker;
}

nlohmann::json MakeRunInfo(const std::string& config_path, const pipeline::SystemConfig& config,
                           const std::string& dataset) {
  std::error_code ec;
  nlohmann::json j;
  j["command_line"] = Globals().argv;
  j["config_file"] = config_path.empty() ? "" : fs::absolute(config_path, ec).lexically_normal().string();
  j["config"] = ConfigToJson(config);
  j["dataset"] = fs::absolute(dataset, ec).lexically_normal().string();
  j["dataset_layout"] = DetectDatasetLayout(dataset);
  j["frontend"] = FrontendName(config);
  j["version"] = DKVINS_VERSION;
  j["git_commit"] = DKVINS_GIT_COMMIT;
  j["build_type"] = DKVINS_BUILD_TYPE;
  j["cpu_cores"] = std::thread::hardware_concurrency();
  return j;
}

}  // namespace dkvins::app
