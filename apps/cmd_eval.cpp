// dkvins eval: ATE/RPE of an estimated trajectory against ground truth (evo-compatible numbers).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "command_registry.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "eval/eval_json.h"
#include "eval/metrics.h"
#include "eval/plot.h"
#include "eval/trajectory_input.h"
#include "io/trajectory_io.h"

namespace dkvins::app {
namespace {

struct EvalArgs {
  std::vector<std::string> est;
  std::string gt, align = "se3", rpe_unit = "frames", json, plot;
  double max_diff = 0.01, rpe_delta = 1.0;
};

// One row of the table: metric first (scripts read `$1 == "ATE"`: $2 rmse, $8 count).
void PrintRow(const std::string& metric, const eval::ErrorStats& s, const std::string& name) {
  std::cout << fmt::format("{:<8} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f} {:>7}  {}\n", metric,
                           s.rmse, s.mean, s.median, s.std, s.min, s.max, s.count, name);
}

// Legend/table names: file names, or the paths where two file names are the same.
std::vector<std::string> DisplayNames(const std::vector<std::string>& paths) {
  std::vector<std::string> names;
  for (const auto& p : paths) names.push_back(std::filesystem::path(p).filename().string());
  for (size_t i = 0; i < names.size(); ++i)
    for (size_t j = 0; j < names.size(); ++j)
      if (i != j && names[i] == names[j]) return paths;
  return names;
}

void CheckTimeOverlap(const Trajectory& est, const std::string& est_path, const Trajectory& gt, const std::string& gt_path,
                      double max_diff) {
  const Timestamp slack = static_cast<Timestamp>(max_diff * 1e9);
  if (est.back().t + slack < gt.front().t || est.front().t > gt.back().t + slack)
    throw DataError(fmt::format("--est {} ({:.3f} .. {:.3f} s) and --gt {} ({:.3f} .. {:.3f} s) do not overlap in time: "
                                "ground truth of another sequence?",
                                est_path, ToSeconds(est.front().t), ToSeconds(est.back().t), gt_path,
                                ToSeconds(gt.front().t), ToSeconds(gt.back().t)));
}

int Run(const EvalArgs& a) {
  eval::EvalOptions opt;
  opt.alignment = eval::ParseAlignment(a.align);
  opt.rpe_unit = eval::ParseRpeUnit(a.rpe_unit);
  opt.max_diff_s = a.max_diff;
  opt.rpe_delta = a.rpe_delta;
  if (const std::string err = opt.Check(); !err.empty()) throw ConfigError("dkvins eval: " + err);

  const Trajectory gt = eval::ReadTrajectoryInput(a.gt, "--gt");
  const std::vector<std::string> names = DisplayNames(a.est);
  std::vector<Trajectory> ests;
  std::vector<eval::EvalResult> results;
  for (const auto& path : a.est) {
    ests.push_back(eval::ReadTrajectoryInput(path, "--est"));
    CheckTimeOverlap(ests.back(), path, gt, a.gt, opt.max_diff_s);
    try {
      results.push_back(eval::Evaluate(ests.back(), gt, opt));
    } catch (const DataError& e) {
      throw DataError(fmt::format("--est {}: {}", path, e.what()));
    }
  }

  std::cout << fmt::format("ground truth: {} ({} poses)\n", a.gt, gt.size());
  for (size_t k = 0; k < results.size(); ++k) {
    const auto& r = results[k];
    std::cout << fmt::format("estimate:     {} ({} poses): matched {} of max. {} poses (|dt| <= {} s), alignment {}",
                             a.est[k], ests[k].size(), r.ate.matched.association.size(),
                             std::min(ests[k].size(), gt.size()), opt.max_diff_s, eval::ToString(opt.alignment));
    if (opt.alignment == eval::Alignment::kSim3) std::cout << fmt::format(", scale {:.6f}", r.ate.matched.alignment.scale);
    std::cout << "\n";
  }
  std::cout << "\n"
            << fmt::format("{:<8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>7}  {}\n", "metric", "rmse", "mean",
                           "median", "std", "min", "max", "count", "estimate");
  for (size_t k = 0; k < results.size(); ++k) PrintRow("ATE", results[k].ate.stats, names[k]);
  for (size_t k = 0; k < results.size(); ++k) PrintRow("RPE", results[k].rpe.stats, names[k]);
  for (size_t k = 0; k < results.size(); ++k) PrintRow("ATE_deg", results[k].ate.rot_stats, names[k]);
  for (size_t k = 0; k < results.size(); ++k) PrintRow("RPE_deg", results[k].rpe.rot_stats, names[k]);
  for (size_t k = 0; k < results.size(); ++k)
    if (results[k].rpe.stats.count == 0)
      std::cout << "RPE of " << names[k] << ": no pose pair for this delta (try a smaller --rpe-delta)\n";
  std::cout << fmt::format("(ATE/RPE in m, ATE_deg/RPE_deg rotation angle in degrees as evo -r angle_deg; RPE delta {} {}, "
                           "consecutive pairs)\n",
                           opt.rpe_delta, eval::ToString(opt.rpe_unit));

  if (!a.json.empty()) {
    nlohmann::json j;
    if (results.size() == 1) {
      j = eval::ToJson(results[0]);
      j["est"] = a.est[0];
    } else {
      j["estimates"] = nlohmann::json::array();
      for (size_t k = 0; k < results.size(); ++k) {
        nlohmann::json e = eval::ToJson(results[k]);
        e["est"] = a.est[k];
        j["estimates"].push_back(e);
      }
    }
    j["gt"] = a.gt;
    WriteFileAtomically(a.json, j.dump(2) + "\n");
    std::cout << "wrote " << a.json << "\n";
  }
  if (!a.plot.empty()) {
    std::vector<eval::NamedResult> named;
    for (size_t k = 0; k < results.size(); ++k) named.push_back({names[k], &results[k]});
    eval::PlotOptions po;
    po.title = (results.size() == 1 ? names[0] : std::to_string(results.size()) + " estimates") + " vs " +
               std::filesystem::path(a.gt).filename().string();
    eval::PlotEvaluations(a.plot, gt, named, po);
    std::cout << "wrote " << a.plot << "\n";
  }
  return kExitOk;
}

CommandRegistrar reg("eval", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<EvalArgs>();
  auto* sub = app.add_subcommand("eval", "ATE/RPE (m and deg) of one or more estimates against ground truth");
  sub->add_option("--est", args->est, "estimated trajectory (TUM or EuRoC csv); several: one table, one plot")
      ->required()
      ->expected(1, -1);
  sub->add_option("--gt", args->gt, "ground truth (TUM, EuRoC csv or ASL ground-truth csv)")->required();
  sub->add_option("--align", args->align, "se3 | sim3 | posyaw | none (evo -a = se3, -a --correct_scale = sim3)")
      ->capture_default_str();
  sub->add_option("--max-diff", args->max_diff, "max. |dt| in s for association")->capture_default_str();
  sub->add_option("--rpe-delta", args->rpe_delta, "RPE delta")->capture_default_str();
  sub->add_option("--rpe-unit", args->rpe_unit, "frames | m")->capture_default_str();
  sub->add_option("--json", args->json, "write the results as JSON");
  sub->add_option("--plot", args->plot, "write a PNG plot (top and side views, translation and rotation error over time)");
  return [args] { return Run(*args); };
});

}  // namespace
}  // namespace dkvins::app
