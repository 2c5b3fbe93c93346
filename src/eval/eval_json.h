// JSON form of evaluation results (for `dkvins eval --json` and stats files).
#pragma once
#include <nlohmann/json.hpp>

#include "eval/metrics.h"

namespace dkvins::eval {

nlohmann::json ToJson(const ErrorStats& s);
nlohmann::json ToJson(const AlignResult& a);
// {"options":{...}, "num_est", "num_gt", "matched", "alignment":{...},
//  "ate":{rmse, mean, median, std, min, max, sse, count}, "rpe":{...}}
nlohmann::json ToJson(const EvalResult& r);

}  // namespace dkvins::eval
