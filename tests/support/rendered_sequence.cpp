#include "support/rendered_sequence.h"

#include "sim/euroc_writer.h"
#include "support/shared_product.h"

namespace dkvins::test {
namespace fs = std::filesystem;

fs::path SharedRenderedSequence(const std::string& cache_name, const std::string& name,
                                const sim::SimOptions& options) {
  return SharedProduct(cache_name, name, [&](const fs::path& dir) {
    sim::SimOptions o = options;
    o.progress = false;
    sim::WriteEurocSequence(o, dir.string());
  });
}

}  // namespace dkvins::test
