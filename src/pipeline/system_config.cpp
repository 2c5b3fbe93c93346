#include "pipeline/system_config.h"

namespace dkvins::pipeline {

std::string SystemConfig::Check() const {
  if (queue_capacity < 1) return "queue_capacity must be >= 1";
  std::string e = estimator.Check();
  if (!e.empty()) return "estimator: " + e;
  e = msckf.Check();
  if (!e.empty()) return "msckf: " + e;
  e = frontend.Check();
  if (!e.empty()) return "frontend: " + e;
  e = loop.Check();
  if (!e.empty()) return e;
  e = map.Check();
  if (!e.empty()) return "map: " + e;
  return "";
}

void SystemConfig::Load(const ConfigNode& n) {
  focal_px_from_calibration = !(n.Has("estimator") && n.Child("estimator").Has("focal_px"));
  ransac_focal_px_from_calibration = !(n.Has("frontend") && n.Child("frontend").Has("ransac_focal_px"));
  LoadFields(n, this);
  // Stereo matching only where the estimator uses it.
  frontend.stereo = frontend.stereo && backend::UsesStereo(estimator.mode);
  const std::string err = Check();
  if (!err.empty()) throw ConfigError(n.file() + ": " + err);
}

void SystemConfig::Save(YAML::Node& n) const { SaveFields(*this, n); }

bool SystemConfig::operator==(const SystemConfig& o) const { return FieldsEqual(*this, o); }

SystemConfig SystemConfig::LoadFile(const std::string& path) {
  SystemConfig c;
  c.Load(ConfigNode::LoadFile(path));
  return c;
}

}  // namespace dkvins::pipeline
