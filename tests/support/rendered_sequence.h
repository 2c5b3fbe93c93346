// A simulated EuRoC folder shared by the test processes of one executable (shared_product.h).
#pragma once
#include <filesystem>
#include <string>

#include "sim/sim_options.h"

namespace dkvins::test {

// A simulated EuRoC folder (sim::WriteEurocSequence) rendered once per executable; `name`
// must identify the options (the caller's choice, e.g. "easy_seed2_6s").
std::filesystem::path SharedRenderedSequence(const std::string& cache_name, const std::string& name,
                                             const sim::SimOptions& options);

}  // namespace dkvins::test
