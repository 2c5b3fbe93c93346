// YAML configuration access with errors that name the file, the key and the expected type.
//
// Option structs list their fields once (core/option_fields.h): Load, Save, operator== and the
// known keys come from that list; Check() stays hand-written (see ARCHITECTURE.md).
#pragma once
#include <Eigen/Core>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "core/error.h"

namespace dkvins {

class ConfigNode {
 public:
  // Parses a YAML file; an OpenCV-style "%YAML:1.0" first line is accepted.
  static ConfigNode LoadFile(const std::string& path);
  static ConfigNode LoadString(const std::string& text, const std::string& source_name);

  ConfigNode(YAML::Node node, std::string file, std::string prefix);

  bool Has(const std::string& key) const;
  // Reads key into *value if present (else leaves the default); wrong type -> ConfigError.
  template <typename T>
  bool Get(const std::string& key, T* value) const;
  // Like Get, but a missing key is an error.
  template <typename T>
  void Require(const std::string& key, T* value) const;
  // A nested map; marks the key as used. Missing -> empty node (Has() false for all keys).
  ConfigNode Child(const std::string& key) const;
  // Throws ConfigError listing keys of this map that no Get/Require/Child asked for.
  void CheckNoUnknownKeys() const;
  // Marks a key as known without reading it (for keys kept only for other tools).
  void Ignore(const std::string& key) const;

  const YAML::Node& yaml() const { return node_; }
  const std::string& file() const { return file_; }
  std::string KeyPath(const std::string& key) const;
  // "file: key 'a.b': message"
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

 private:
  YAML::Node Lookup(const std::string& key) const;

  YAML::Node node_;
  std::string file_;
  std::string prefix_;
  std::shared_ptr<std::set<std::string>> used_;
};

// Emits a YAML node as text (block style).
std::string ToYamlString(const YAML::Node& node);

// Helpers for Save(): Eigen matrices as flat row-major lists.
template <typename Derived>
YAML::Node MatrixToYaml(const Eigen::MatrixBase<Derived>& m) {
  YAML::Node n;
  n.SetStyle(YAML::EmitterStyle::Flow);
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) n.push_back(static_cast<double>(m(r, c)));
  return n;
}

}  // namespace dkvins
