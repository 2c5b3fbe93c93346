// dkvins eval: ATE/RPE of an estimated trajectory against ground truth (evo-compatible numbers).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "command_registry.h"
#include "core/error.h"
#include "eval/eval_json.h"
#include "eval/metrics.h"
#include "eval/plot.h"
#include "io/trajectory_io.h"

namespace dkvins::app {
namespace {

struct EvalArgs {
  std::string est, gt, align = "se3", rpe_unit = "frames", json, plot;
  double max_diff = 0.01, rpe_delta = 1.0;
};

void PrintStats(const std::string& name, const eval::ErrorStats& s) {
  std::cout << fmt::format("{:<4} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f} {:>10.6f} {:>7}\n", name, s.rmse,
                           s.mean, s.median, s.std, s.min, s.max, s.count);
}

void WriteTextAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw DataError(fmt::format("{}: cannot write", path));
    out << text;
    out.flush();
    if (!out) throw DataError(fmt::format("{}: write failed", path));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw DataError(fmt::format("{}: cannot rename into place: {}", path, ec.message()));
}

int Run(const EvalArgs& a) {
  eval::EvalOptions opt;
  opt.alignment = eval::ParseAlignment(a.align);
  opt.rpe_unit = eval::ParseRpeUnit(a.rpe_unit);
  opt.max_diff_s = a.max_diff;
  opt.rpe_delta = a.rpe_delta;
  if (const std::string err = opt.Check(); !err.empty()) throw ConfigError("dkvins eval: " + err);

  Diagnostics diag;
  const Trajectory est = ReadTrajectoryAuto(a.est, &diag);
  const Trajectory gt = ReadTrajectoryAuto(a.gt, &diag);
  const eval::EvalResult r = eval::Evaluate(est, gt, opt);

  std::cout << fmt::format("estimate:     {} ({} poses)\nground truth: {} ({} poses)\n", a.est, est.size(), a.gt,
                           gt.size());
  std::cout << fmt::format("matched {} of max. {} poses (|dt| <= {} s), alignment {}", r.ate.matched.association.size(),
                           std::min(est.size(), gt.size()), opt.max_diff_s, eval::ToString(opt.alignment));
  if (opt.alignment == eval::Alignment::kSim3) std::cout << fmt::format(", scale {:.6f}", r.ate.matched.alignment.scale);
  std::cout << "\n\n";
  std::cout << fmt::format("{:<4} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>7}\n", "[m]", "rmse", "mean",
                           "median", "std", "min", "max", "count");
  PrintStats("ATE", r.ate.stats);
  PrintStats("RPE", r.rpe.stats);
  if (r.rpe.stats.count == 0) std::cout << "RPE: no pose pair for this delta (try a smaller --rpe-delta)\n";
  std::cout << fmt::format("(RPE: translation part, delta {} {}, consecutive pairs)\n", opt.rpe_delta,
                           eval::ToString(opt.rpe_unit));
  if (diag.NumWarnings() > 0) std::cout << diag.NumWarnings() << " input warning(s), see log\n";

  if (!a.json.empty()) {
    nlohmann::json j = eval::ToJson(r);
    j["est"] = a.est;
    j["gt"] = a.gt;
    j["warnings"] = diag.NumWarnings();
    WriteTextAtomically(a.json, j.dump(2) + "\n");
  }
  if (!a.plot.empty()) {
    eval::PlotOptions po;
    po.title = std::filesystem::path(a.est).filename().string() + " vs " +
               std::filesystem::path(a.gt).filename().string();
    eval::PlotTrajectories(a.plot, gt, r, po);
  }
  return 0;
}

CommandRegistrar reg("eval", [](CLI::App& app) -> std::function<int()> {
  auto args = std::make_shared<EvalArgs>();
  auto* sub = app.add_subcommand("eval", "ATE/RPE of an estimate against ground truth (TUM or EuRoC csv)");
  sub->add_option("--est", args->est, "estimated trajectory (TUM or EuRoC csv)")->required();
  sub->add_option("--gt", args->gt, "ground truth (TUM, EuRoC csv or ASL ground-truth csv)")->required();
  sub->add_option("--align", args->align, "se3 | sim3 | posyaw | none (evo -a = se3, -a --correct_scale = sim3)")
      ->capture_default_str();
  sub->add_option("--max-diff", args->max_diff, "max. |dt| in s for association")->capture_default_str();
  sub->add_option("--rpe-delta", args->rpe_delta, "RPE delta")->capture_default_str();
  sub->add_option("--rpe-unit", args->rpe_unit, "frames | m")->capture_default_str();
  sub->add_option("--json", args->json, "write the results as JSON");
  sub->add_option("--plot", args->plot, "write a PNG plot (top view + error over time)");
  return [args] { return Run(*args); };
});

}  // namespace
}  // namespace dkvins::app
