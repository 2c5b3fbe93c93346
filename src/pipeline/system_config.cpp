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
  return "";
}

void SystemConfig::Load(const ConfigNode& n) {
  focal_px_from_calibration = !(n.Has("estimator") && n.Child("estimator").Has("focal_px"));
  ransac_focal_px_from_calibration = !(n.Has("frontend") && n.Child("frontend").Has("ransac_focal_px"));
  if (n.Has("estimator")) estimator.Load(n.Child("estimator"));
  if (n.Has("msckf")) msckf.Load(n.Child("msckf"));
  if (n.Has("frontend")) frontend.Load(n.Child("frontend"));
  if (n.Has("loop")) loop.Load(n.Child("loop"));
  n.Get("queue_capacity", &queue_capacity);
  n.CheckNoUnknownKeys();
  // Stereo matching only where the estimator uses it.
  frontend.stereo = frontend.stereo && backend::UsesStereo(estimator.mode);
  const std::string err = Check();
  if (!err.empty()) throw ConfigError(n.file() + ": " + err);
}

void SystemConfig::Save(YAML::Node& n) const {
  YAML::Node e, m, f, l;
  estimator.Save(e);
  msckf.Save(m);
  frontend.Save(f);
  loop.Save(l);
  n["estimator"] = e;
  n["msckf"] = m;
  n["frontend"] = f;
  n["loop"] = l;
  n["queue_capacity"] = queue_capacity;
}

SystemConfig SystemConfig::LoadFile(const std::string& path) {
  SystemConfig c;
  c.Load(ConfigNode::LoadFile(path));
  return c;
}

}  // namespace dkvins::pipeline
