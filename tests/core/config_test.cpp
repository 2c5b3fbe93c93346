#include "core/config.h"

#include <gtest/gtest.h>

namespace dkvins {
namespace {

struct DemoOptions {
  int window = 10;
  double sigma = 1.5;
  bool flag = false;
  std::string name = "klt";
  std::vector<double> values = {1, 2};

  void Load(const ConfigNode& n) {
    n.Get("window", &window);
    n.Get("sigma", &sigma);
    n.Get("flag", &flag);
    n.Get("name", &name);
    n.Get("values", &values);
    n.CheckNoUnknownKeys();
  }
  void Save(YAML::Node& n) const {
    n["window"] = window;
    n["sigma"] = sigma;
    n["flag"] = flag;
    n["name"] = name;
    n["values"] = values;
  }
  bool operator==(const DemoOptions& o) const {
    return window == o.window && sigma == o.sigma && flag == o.flag && name == o.name && values == o.values;
  }
};

TEST(Config, ReadsValuesAndKeepsDefaults) {
  auto n = ConfigNode::LoadString("window: 7\nname: orb\n", "demo.yaml");
  DemoOptions o;
  o.Load(n);
  EXPECT_EQ(o.window, 7);
  EXPECT_EQ(o.name, "orb");
  EXPECT_EQ(o.sigma, 1.5);
}

TEST(Config, RoundTrip) {
  DemoOptions a;
  a.window = 3;
  a.sigma = 0.1 + 0.2;  // not exactly representable in short decimal
  a.flag = true;
  a.values = {1e-9, -3.25, 1.0 / 3.0};
  YAML::Node node;
  a.Save(node);
  DemoOptions b;
  b.Load(ConfigNode::LoadString(ToYamlString(node), "round_trip"));
  EXPECT_TRUE(a == b);
}

TEST(Config, WrongTypeNamesFileKeyAndType) {
  auto n = ConfigNode::LoadString("window: ten\n", "cfg/demo.yaml");
  DemoOptions o;
  try {
    o.Load(n);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cfg/demo.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'window'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("integer"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'ten'"), std::string::npos) << msg;
  }
}

TEST(Config, UnknownKeyIsAnError) {
  auto n = ConfigNode::LoadString("window: 3\nwindwo: 4\n", "demo.yaml");
  DemoOptions o;
  try {
    o.Load(n);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("windwo"), std::string::npos);
  }
}

TEST(Config, NestedKeyPathsAndRequire) {
  auto n = ConfigNode::LoadString("frontend:\n  count: x\n", "demo.yaml");
  int count = 0;
  try {
    n.Child("frontend").Get("count", &count);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("frontend.count"), std::string::npos) << e.what();
  }
  double missing = 0;
  EXPECT_THROW(n.Child("frontend").Require("missing", &missing), ConfigError);
}

TEST(Config, MalformedYamlReportsLine) {
  try {
    ConfigNode::LoadString("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("line"), std::string::npos);
  }
}

TEST(Config, AcceptsOpenCvHeaderAndMatrices) {
  auto n = ConfigNode::LoadString("%YAML:1.0\nT:\n  rows: 2\n  cols: 2\n  data: [1, 2, 3, 4]\n", "s.yaml");
  std::vector<double> v;
  n.Get("T", &v);
  EXPECT_EQ(v, (std::vector<double>{1, 2, 3, 4}));
}

TEST(Config, ListOfNumbersRejectsText) {
  auto n = ConfigNode::LoadString("v: [1, two]\n", "s.yaml");
  std::vector<double> v;
  EXPECT_THROW(n.Get("v", &v), ConfigError);
}

TEST(Config, MissingFileIsConfigError) {
  EXPECT_THROW(ConfigNode::LoadFile("/nonexistent/dir/x.yaml"), ConfigError);
}

}  // namespace
}  // namespace dkvins
