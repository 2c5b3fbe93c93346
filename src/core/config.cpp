#include "core/config.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace dkvins {
namespace {

std::string Describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return fmt::format("a list of {} items", n.size());
  return "a map";
}

template <typename T>
bool ParseScalar(const YAML::Node& n, T* out) {
  if (!n.IsScalar()) return false;
  try {
    *out = n.as<T>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}

bool ParseDouble(const YAML::Node& n, double* out) {
  if (!ParseScalar(n, out)) return false;
  return true;  // inf/nan spelled .inf/.nan are accepted by YAML; Check() rejects them where needed
}

template <typename T>
const char* TypeName();
template <> const char* TypeName<bool>() { return "boolean (true/false)"; }
template <> const char* TypeName<int>() { return "integer"; }
template <> const char* TypeName<long>() { return "integer"; }
template <> const char* TypeName<long long>() { return "integer"; }
template <> const char* TypeName<double>() { return "number"; }
template <> const char* TypeName<std::string>() { return "string"; }

template <typename T>
bool Convert(const YAML::Node& n, T* out) {
  return ParseScalar(n, out);
}
template <>
bool Convert(const YAML::Node& n, double* out) {
  return ParseDouble(n, out);
}
template <>
bool Convert(const YAML::Node& n, bool* out) {
  if (!n.IsScalar()) return false;
  const std::string s = n.Scalar();
  if (s == "true" || s == "True" || s == "TRUE") return *out = true, true;
  if (s == "false" || s == "False" || s == "FALSE") return *out = false, true;
  return false;
}
template <>
bool Convert(const YAML::Node& n, std::string* out) {
  if (!n.IsScalar()) return false;
  *out = n.Scalar();
  return true;
}

// Reads a flat list of numbers, or an OpenCV-style {rows, cols, data} matrix.
bool ReadNumberList(const YAML::Node& n, std::vector<double>* out, int* rows, int* cols) {
  // Not `YAML::Node data = n; data = n["data"];`: yaml-cpp nodes are references, so that
  // assignment would overwrite n itself.
  const bool matrix = n.IsMap() && n["data"];
  const YAML::Node data = matrix ? n["data"] : n;
  *rows = *cols = -1;
  if (matrix) {
    if (n["rows"]) *rows = n["rows"].as<int>(-1);
    if (n["cols"]) *cols = n["cols"].as<int>(-1);
  }
  if (!data.IsSequence()) return false;
  out->clear();
  for (const auto& item : data) {
    double v;
    if (!ParseDouble(item, &v)) return false;
    out->push_back(v);
  }
  return true;
}

}  // namespace

ConfigNode ConfigNode::LoadString(const std::string& text, const std::string& source_name) {
  std::string body = text;
  if (body.rfind("%YAML:", 0) == 0) {  // OpenCV FileStorage header, not valid YAML 1.2
    const auto nl = body.find('\n');
    body = nl == std::string::npos ? "" : body.substr(nl + 1);
  }
  try {
    YAML::Node root = YAML::Load(body);
    if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
    if (!root.IsMap()) throw ConfigError(source_name + ": expected a YAML map at top level, got " + Describe(root));
    return ConfigNode(root, source_name, "");
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: line {}: malformed YAML: {}", source_name, e.mark.line + 1, e.msg));
  }
}

ConfigNode ConfigNode::LoadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return LoadString(ss.str(), path);
}

ConfigNode::ConfigNode(YAML::Node node, std::string file, std::string prefix)
    : node_(std::move(node)), file_(std::move(file)), prefix_(std::move(prefix)),
      used_(std::make_shared<std::set<std::string>>()) {}

std::string ConfigNode::KeyPath(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void ConfigNode::Fail(const std::string& key, const std::string& message) const {
  throw ConfigError(fmt::format("{}: key '{}': {}", file_, KeyPath(key), message));
}

YAML::Node ConfigNode::Lookup(const std::string& key) const {
  if (!node_.IsMap()) return YAML::Node();
  return node_[key];
}

bool ConfigNode::Has(const std::string& key) const {
  YAML::Node n = Lookup(key);
  return n.IsDefined();
}

void ConfigNode::Ignore(const std::string& key) const { used_->insert(key); }

ConfigNode ConfigNode::Child(const std::string& key) const {
  used_->insert(key);
  YAML::Node n = Lookup(key);
  if (!n.IsDefined() || n.IsNull()) return ConfigNode(YAML::Node(YAML::NodeType::Map), file_, KeyPath(key));
  if (!n.IsMap()) Fail(key, "expected a map, got " + Describe(n));
  return ConfigNode(n, file_, KeyPath(key));
}

void ConfigNode::CheckNoUnknownKeys() const {
  if (!node_.IsMap()) return;
  std::vector<std::string> unknown;
  for (const auto& kv : node_) {
    const std::string k = kv.first.Scalar();
    if (!used_->count(k)) unknown.push_back(KeyPath(k));
  }
  if (!unknown.empty()) {
    std::string list;
    for (const auto& u : unknown) list += (list.empty() ? "'" : ", '") + u + "'";
    throw ConfigError(fmt::format("{}: unknown key{} {}", file_, unknown.size() > 1 ? "s" : "", list));
  }
}

template <typename T>
bool ConfigNode::Get(const std::string& key, T* value) const {
  used_->insert(key);
  YAML::Node n = Lookup(key);
  if (!n.IsDefined()) return false;
  if constexpr (std::is_same_v<T, std::vector<double>>) {
    int r, c;
    if (!ReadNumberList(n, value, &r, &c)) Fail(key, "expected a list of numbers, got " + Describe(n));
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    std::vector<double> v;
    int r, c;
    if (!ReadNumberList(n, &v, &r, &c)) Fail(key, "expected a list of integers, got " + Describe(n));
    value->clear();
    for (double d : v) {
      if (d != std::floor(d)) Fail(key, "expected a list of integers, got " + Describe(n));
      value->push_back(static_cast<int>(d));
    }
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    if (!n.IsSequence()) Fail(key, "expected a list of strings, got " + Describe(n));
    value->clear();
    for (const auto& item : n) {
      if (!item.IsScalar()) Fail(key, "expected a list of strings, got " + Describe(n));
      value->push_back(item.Scalar());
    }
  } else {
    T v;
    if (!Convert(n, &v)) Fail(key, std::string("expected ") + TypeName<T>() + ", got " + Describe(n));
    *value = v;
  }
  return true;
}

template <typename T>
void ConfigNode::Require(const std::string& key, T* value) const {
  if (!Get(key, value)) Fail(key, "required key is missing");
}

#define DKVINS_INSTANTIATE(T)                                       \
  template bool ConfigNode::Get<T>(const std::string&, T*) const;   \
  template void ConfigNode::Require<T>(const std::string&, T*) const;
DKVINS_INSTANTIATE(bool)
DKVINS_INSTANTIATE(int)
DKVINS_INSTANTIATE(long)
DKVINS_INSTANTIATE(long long)
DKVINS_INSTANTIATE(double)
DKVINS_INSTANTIATE(std::string)
DKVINS_INSTANTIATE(std::vector<double>)
DKVINS_INSTANTIATE(std::vector<int>)
DKVINS_INSTANTIATE(std::vector<std::string>)
#undef DKVINS_INSTANTIATE

std::string ToYamlString(const YAML::Node& node) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << node;
  return std::string(out.c_str()) + "\n";
}

}  // namespace dkvins
