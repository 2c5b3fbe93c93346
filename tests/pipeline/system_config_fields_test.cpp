// The whole run config through its field lists (core/option_fields.h): every field, found by the
// visitor so that a field added later is covered without editing this test, survives Save -> Load
// and counts for ==; every shipped config loads and round-trips; the loop options that could not
// be set before (issue 17) load, save and are checked.
#include <filesystem>
#include <functional>
#include <set>

#include <gtest/gtest.h>

#include "pipeline/system_config.h"
#include "support/test_paths.h"

namespace dkvins::pipeline {
namespace {

using pipeline::SystemConfig;

// Changes the index-th listed field to its attempt-th other value; changed() is false when that
// field has no attempt-th value. Values are tried in turn until the config still loads.
class ChangeField {
 public:
  ChangeField(std::size_t index, int attempt) : index_(index), attempt_(attempt) {}

  template <class T>
  void operator()(const char*, T* field) {
    if (Hit()) changed_ = Change(field);
  }
  template <class E>
  void Enum(const char*, E* field, E (*parse)(const std::string&), std::string (*print)(E)) {
    if (!Hit()) return;
    int found = 0;
    for (int k = 0; k < 16; ++k) {  // the attempt-th other enumerator that prints and parses back
      const E candidate = static_cast<E>(k);
      if (candidate == *field || !PrintsAndParses(candidate, parse, print) || found++ != attempt_) continue;
      *field = candidate;
      changed_ = true;
      return;
    }
  }
  template <class S>
  void Block(const char*, S* block) {
    VisitOptionFields(*block, *this);
  }
  bool changed() const { return changed_; }

 private:
  bool Hit() { return count_++ == index_; }
  bool Change(bool* b) {
    *b = !*b;
    return attempt_ == 0;
  }
  bool Change(int* i) {
    const int steps[] = {1, -1, 2, -2, 10};
    if (attempt_ >= 5) return false;
    *i += steps[attempt_];
    return true;
  }
  bool Change(double* x) {
    const double v = *x;
    const double values[] = {v == 0 ? 0.5 : v * 1.5, v == 0 ? 0.25 : v * 0.5, v + 1, v - 1, -v - 1};
    if (attempt_ >= 5) return false;
    *x = values[attempt_];
    return true;
  }
  bool Change(std::string* s) {
    // Free text, then names that the enumerated string options accept (a new enumerated string
    // option none of these fits makes the round-trip test fail naming its key: add one of its names).
    const char* values[] = {"x", "orb", "msckf", "sparse_schur", "none", "cuda", "lightglue", "ceres", "lk", "own"};
    int found = 0;
    for (const char* v : values) {
      if (*s == v || found++ != attempt_) continue;
      *s = v;
      return true;
    }
    return false;
  }
  template <class E>
  static bool PrintsAndParses(E e, E (*parse)(const std::string&), std::string (*print)(E)) {
    try {
      return parse(print(e)) == e;
    } catch (const ConfigError&) {
      return false;
    }
  }

  std::size_t index_, count_ = 0;
  int attempt_;
  bool changed_ = false;
};

std::vector<std::string> Keys() { return FieldKeys<SystemConfig>(); }

// Tries the changes of field `index` in turn (attempt 0, 1, ...) until one loads back equal after
// Save -> Load; false when none does. A change may be rejected by Check (a bad value for this
// field) or normalized by Load (mono_imu turns frontend.stereo off), so the next one is tried.
bool ChangeThatRoundTrips(std::size_t index, SystemConfig* changed) {
  for (int attempt = 0;; ++attempt) {
    *changed = SystemConfig{};
    ChangeField change(index, attempt);
    VisitOptionFields(*changed, change);
    if (!change.changed()) return false;
    YAML::Node n;
    changed->Save(n);
    try {
      SystemConfig loaded;
      loaded.Load(ConfigNode::LoadString(ToYamlString(n), "round_trip.yaml"));
      if (loaded == *changed) return true;
    } catch (const ConfigError&) {
      // not a valid value for this field: try the next
    }
  }
}

TEST(SystemConfigFields, RoundTripKeepsEveryFieldChangedFromItsDefault) {
  const SystemConfig defaults;
  const std::vector<std::string> keys = Keys();
  ASSERT_GT(keys.size(), 150u);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    SCOPED_TRACE(keys[i]);
    SystemConfig changed;
    if (ChangeThatRoundTrips(i, &changed)) {
      EXPECT_FALSE(changed == defaults) << "the change did not change anything";
    } else {
      ADD_FAILURE() << "no changed value of " << keys[i] << " survives Save -> Load";
    }
  }
}

TEST(SystemConfigFields, ChangingAnyFieldMakesTheConfigAndItsBlockUnequal) {
  // Each block's own operator== must see the fields under its key prefix.
  const std::vector<std::pair<std::string, std::function<bool(const SystemConfig&, const SystemConfig&)>>> blocks = {
      {"estimator.", [](const auto& a, const auto& b) { return a.estimator == b.estimator; }},
      {"estimator.preintegration.",
       [](const auto& a, const auto& b) { return a.estimator.preintegration == b.estimator.preintegration; }},
      {"msckf.", [](const auto& a, const auto& b) { return a.msckf == b.msckf; }},
      {"frontend.", [](const auto& a, const auto& b) { return a.frontend == b.frontend; }},
      {"frontend.descriptor.", [](const auto& a, const auto& b) { return a.frontend.descriptor == b.frontend.descriptor; }},
      {"frontend.learned.", [](const auto& a, const auto& b) { return a.frontend.learned == b.frontend.learned; }},
      {"loop.", [](const auto& a, const auto& b) { return a.loop == b.loop; }},
  };
  const SystemConfig defaults;
  EXPECT_TRUE(defaults == SystemConfig{});
  const std::vector<std::string> keys = Keys();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    SCOPED_TRACE(keys[i]);
    SystemConfig changed;
    ChangeField change(i, 0);
    VisitOptionFields(changed, change);
    ASSERT_TRUE(change.changed());
    EXPECT_FALSE(changed == defaults);
    EXPECT_TRUE(changed == SystemConfig(changed));
    for (const auto& [prefix, equal] : blocks) {
      if (keys[i].rfind(prefix, 0) == 0) {
        EXPECT_FALSE(equal(changed, defaults)) << prefix << " operator== ignores it";
      }
    }
  }
}

TEST(SystemConfigFields, KeysAreUniqueAndIncludeTheFormerlyUnsettableLoopOptions) {
  const std::vector<std::string> keys = Keys();
  const std::set<std::string> unique(keys.begin(), keys.end());
  EXPECT_EQ(unique.size(), keys.size()) << "a key is listed twice: Save would write one field over the other";
  for (const char* k : {"loop.island", "loop.max_verify", "loop.fv_levels_up", "loop.max_translation_m",
                        "loop.fast_threshold", "loop.max_extracted_features", "loop.associate_radius_px"})
    EXPECT_EQ(unique.count(k), 1u) << k;
}

TEST(SystemConfigFields, EveryShippedConfigLoadsAndRoundTrips) {
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::SourceDir() / "configs")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    SCOPED_TRACE(e.path().string());
    const SystemConfig a = SystemConfig::LoadFile(e.path().string());
    YAML::Node saved;
    a.Save(saved);
    SystemConfig b;
    b.Load(ConfigNode::LoadString(ToYamlString(saved), e.path().string()));
    EXPECT_TRUE(a == b);
    YAML::Node again;
    b.Save(again);
    EXPECT_EQ(ToYamlString(saved), ToYamlString(again));
  }
  EXPECT_GE(n, 17);  // configs/euroc (13), sim, tumvi (2), uzhfpv
}

SystemConfig LoadText(const std::string& yaml) {
  SystemConfig c;
  c.Load(ConfigNode::LoadString(yaml, "cfg/run.yaml"));
  return c;
}

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadText(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(SystemConfigFields, LoopDetectorAndDescriberOptionsLoadSaveAndAreChecked) {
  const SystemConfig c = LoadText(
      "loop:\n  island: 5\n  max_verify: 4\n  fv_levels_up: 3\n  max_translation_m: 1.5\n"
      "  fast_threshold: 30\n  max_extracted_features: 800\n  associate_radius_px: 1.5\n");
  EXPECT_EQ(c.loop.detector.island, 5);
  EXPECT_EQ(c.loop.detector.max_verify, 4);
  EXPECT_EQ(c.loop.detector.fv_levels_up, 3);
  EXPECT_EQ(c.loop.detector.max_translation_m, 1.5);
  EXPECT_EQ(c.loop.describer.fast_threshold, 30);
  EXPECT_EQ(c.loop.describer.max_extracted_features, 800);
  EXPECT_EQ(c.loop.describer.associate_radius_px, 1.5);
  YAML::Node n;
  c.Save(n);
  EXPECT_EQ(n["loop"]["island"].as<int>(), 5);
  EXPECT_EQ(n["loop"]["associate_radius_px"].as<double>(), 1.5);

  EXPECT_EQ(ErrorOf("loop:\n  island: -1\n"), "cfg/run.yaml: loop.island must be >= 0, got -1");
  EXPECT_EQ(ErrorOf("loop:\n  max_verify: 0\n"), "cfg/run.yaml: loop.max_verify must be >= 1, got 0");
  EXPECT_EQ(ErrorOf("loop:\n  fv_levels_up: -2\n"), "cfg/run.yaml: loop.fv_levels_up must be >= 0, got -2");
  EXPECT_EQ(ErrorOf("loop:\n  max_translation_m: 0\n"), "cfg/run.yaml: loop.max_translation_m must be > 0, got 0");
  EXPECT_EQ(ErrorOf("loop:\n  fast_threshold: 300\n"), "cfg/run.yaml: loop: fast_threshold must be in [1, 255], got 300");
  EXPECT_EQ(ErrorOf("loop:\n  max_extracted_features: 0\n"),
            "cfg/run.yaml: loop: max_extracted_features must be >= 1, got 0");
  EXPECT_EQ(ErrorOf("loop:\n  associate_radius_px: x\n"),
            "cfg/run.yaml: key 'loop.associate_radius_px': expected number, got 'x'");
}

TEST(SystemConfigFields, EnumErrorsNameFileAndKey) {
  EXPECT_EQ(ErrorOf("estimator:\n  mode: foo\n"),
            "cfg/run.yaml: key 'estimator.mode': unknown sensor mode 'foo' (expected stereo_imu, mono_imu or stereo)");
  EXPECT_EQ(ErrorOf("loop:\n  mode: 5dof\n"), "cfg/run.yaml: key 'loop.mode': must be 4dof or 6dof, got '5dof'");
  EXPECT_EQ(ErrorOf("loop:\n  fundamental: sometimes\n"),
            "cfg/run.yaml: key 'loop.fundamental': must be auto, always or never, got 'sometimes'");
}

}  // namespace
}  // namespace dkvins::pipeline
