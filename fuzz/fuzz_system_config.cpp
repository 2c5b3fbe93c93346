// SystemConfig (and ConfigNode) on arbitrary text: either a config or a ConfigError, never a
// crash, hang or other exception.
#include <cstddef>
#include <cstdint>
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/error.h"
#include "pipeline/system_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    dkvins::pipeline::SystemConfig c;
    c.Load(dkvins::ConfigNode::LoadString(text, "fuzz.yaml"));
    YAML::Node out;
    c.Save(out);  // a loaded config must save (and be valid)
    if (!c.Check().empty()) __builtin_trap();
  } catch (const dkvins::Error&) {
  }
#if DKVINS_FUZZ_TOLERATE_KNOWN
  catch (const YAML::Exception&) {  // triage only, see fuzz/CMakeLists.txt
  }
#endif
  return 0;
}
