#include "pipeline/calibration_report.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "io/trajectory_io.h"

namespace dkvins::pipeline {
namespace {

std::vector<double> RowMajor4x4(const SE3& T) {
  std::vector<double> v;
  const Mat3 R = T.R();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) v.push_back(R(r, c));
    v.push_back(T.t()(r));
  }
  for (double x : {0.0, 0.0, 0.0, 1.0}) v.push_back(x);
  return v;
}

}  // namespace

nlohmann::json CalibrationJson(const backend::CalibrationStats& c) {
  nlohmann::json j;
  j["td_estimated"] = c.td_estimated;
  j["td_s"] = c.td_s;
  nlohmann::json h = nlohmann::json::array();
  for (const auto& [t, td] : c.td_history) h.push_back({t, td});
  j["td_history"] = h;  // [keyframe t (ns, IMU clock), td (s)]
  j["extrinsics_estimated"] = c.extrinsics_estimated;
  j["extrinsics_status"] = c.extrinsics_status;
  j["solves_extrinsics_released"] = c.solves_extrinsics_released;
  j["solves_extrinsics_fixed"] = c.solves_extrinsics_fixed;
  nlohmann::json ext = nlohmann::json::array();
  for (const SE3& T : c.T_B_C) ext.push_back(RowMajor4x4(T));
  j["T_B_C"] = ext;
  return j;
}

std::string CalibrationYaml(const backend::CalibrationStats& c) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "td_s" << YAML::Value << c.td_s << YAML::Comment("t_imu = t_cam + td");
  e << YAML::Key << "td_estimated" << YAML::Value << c.td_estimated;
  e << YAML::Key << "td_history" << YAML::Comment("[keyframe t (s, IMU clock), td (s)] per keyframe") << YAML::Value
    << YAML::BeginSeq;
  for (const auto& [t, td] : c.td_history)
    e << YAML::Flow << YAML::BeginSeq << io::FormatNsAsSeconds(t) << td << YAML::EndSeq;
  e << YAML::EndSeq;
  e << YAML::Key << "extrinsics_estimated" << YAML::Value << c.extrinsics_estimated;
  e << YAML::Key << "extrinsics_status" << YAML::Value << c.extrinsics_status;
  for (size_t k = 0; k < c.T_B_C.size(); ++k) {
    e << YAML::Key << fmt::format("cam{}", k) << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "T_BS" << YAML::Value << YAML::BeginMap << YAML::Key << "rows" << YAML::Value << 4
      << YAML::Key << "cols" << YAML::Value << 4 << YAML::Key << "data" << YAML::Value << YAML::Flow
      << RowMajor4x4(c.T_B_C[k]) << YAML::EndMap;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace dkvins::pipeline
