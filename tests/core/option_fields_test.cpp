// core/option_fields.h: one field list gives Load (defaults kept, file/key errors, unknown keys
// rejected), Save, field-by-field equality and the dotted key list, nested blocks and enums included.
#include "core/option_fields.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace dkvins {
namespace {

enum class Shape { kRound, kSquare };
Shape ParseShape(const std::string& s) {
  if (s == "round") return Shape::kRound;
  if (s == "square") return Shape::kSquare;
  throw ConfigError("must be round or square, got '" + s + "'");
}
std::string ToString(Shape s) { return s == Shape::kRound ? "round" : "square"; }

struct InnerOptions {
  int count = 3;
  std::vector<double> weights = {0.5, 1.5};
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("count", &o.count);
    v("weights", &o.weights);
  }
  void Load(const ConfigNode& n) {
    LoadFields(n, this);
    if (count < 0) n.Fail("count", "must be >= 0");  // a block's own check runs when it is read
  }
};

struct OuterOptions {
  bool on = false;
  double sigma = 1.5;
  std::string name = "klt";
  Shape shape = Shape::kRound;
  InnerOptions inner;
  int not_an_option = 7;  // not listed: neither loaded, saved nor compared
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("on", &o.on);
    v("sigma", &o.sigma);
    v("name", &o.name);
    v.Enum("shape", &o.shape, ParseShape, ToString);
    v.Block("inner", &o.inner);
  }
  void Load(const ConfigNode& n) { LoadFields(n, this); }
};

OuterOptions Parse(const std::string& yaml) {
  OuterOptions o;
  o.Load(ConfigNode::LoadString(yaml, "cfg/demo.yaml"));
  return o;
}

std::string ErrorOf(const std::string& yaml) {
  try {
    Parse(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(OptionFields, LoadReadsListedKeysAndKeepsDefaultsOfMissingOnes) {
  const OuterOptions o = Parse("sigma: 0.25\nshape: square\ninner:\n  weights: [1, 2, 3]\n");
  EXPECT_EQ(o.sigma, 0.25);
  EXPECT_EQ(o.shape, Shape::kSquare);
  EXPECT_EQ(o.inner.weights, (std::vector<double>{1, 2, 3}));
  EXPECT_FALSE(o.on);
  EXPECT_EQ(o.name, "klt");
  EXPECT_EQ(o.inner.count, 3);
}

TEST(OptionFields, ErrorsNameFileAndDottedKey) {
  EXPECT_EQ(ErrorOf("inner:\n  count: many\n"), "cfg/demo.yaml: key 'inner.count': expected integer, got 'many'");
  EXPECT_EQ(ErrorOf("shape: oval\n"), "cfg/demo.yaml: key 'shape': must be round or square, got 'oval'");
  EXPECT_EQ(ErrorOf("inner:\n  count: -1\n"), "cfg/demo.yaml: key 'inner.count': must be >= 0");
  EXPECT_EQ(ErrorOf("inner:\n  cnt: 1\n"), "cfg/demo.yaml: unknown key 'inner.cnt'");
  EXPECT_EQ(ErrorOf("not_an_option: 1\n"), "cfg/demo.yaml: unknown key 'not_an_option'");
}

TEST(OptionFields, SaveThenLoadGivesEqualOptions) {
  OuterOptions a;
  a.on = true;
  a.sigma = 0.1 + 0.2;  // needs all 17 digits
  a.name = "orb";
  a.shape = Shape::kSquare;
  a.inner.count = 9;
  a.inner.weights = {1.0 / 3.0};
  YAML::Node n;
  SaveFields(a, n);
  EXPECT_EQ(n["shape"].as<std::string>(), "square");
  EXPECT_EQ(n["inner"]["count"].as<int>(), 9);
  EXPECT_FALSE(n["not_an_option"]);
  const OuterOptions b = Parse(ToYamlString(n));
  EXPECT_TRUE(FieldsEqual(a, b));
  EXPECT_FALSE(FieldsEqual(a, OuterOptions{}));
}

TEST(OptionFields, EqualityLooksAtEveryListedFieldAndOnlyThose) {
  const OuterOptions base;
  auto differs = [&](auto change) {
    OuterOptions o;
    change(o);
    return !FieldsEqual(base, o);
  };
  EXPECT_TRUE(differs([](OuterOptions& o) { o.on = true; }));
  EXPECT_TRUE(differs([](OuterOptions& o) { o.sigma = 2; }));
  EXPECT_TRUE(differs([](OuterOptions& o) { o.name = "x"; }));
  EXPECT_TRUE(differs([](OuterOptions& o) { o.shape = Shape::kSquare; }));
  EXPECT_TRUE(differs([](OuterOptions& o) { o.inner.count = 4; }));
  EXPECT_TRUE(differs([](OuterOptions& o) { o.inner.weights.push_back(2); }));
  EXPECT_FALSE(differs([](OuterOptions& o) { o.not_an_option = 8; }));
}

TEST(OptionFields, KeysAreDottedInListingOrder) {
  EXPECT_EQ(FieldKeys<OuterOptions>(),
            (std::vector<std::string>{"on", "sigma", "name", "shape", "inner.count", "inner.weights"}));
}

}  // namespace
}  // namespace dkvins
