#include "eval/metrics.h"

#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::eval {

std::string ToString(RpeUnit u) { return u == RpeUnit::kFrames ? "frames" : "m"; }

RpeUnit ParseRpeUnit(const std::string& s) {
  if (s == "frames" || s == "f") return RpeUnit::kFrames;
  if (s == "m" || s == "meters") return RpeUnit::kMeters;
  throw ConfigError(fmt::format("RPE unit '{}' unknown (expected frames or m)", s));
}

std::string EvalOptions::Check() const {
  if (!(max_diff_s >= 0) || !std::isfinite(max_diff_s))
    return fmt::format("max_diff_s must be a finite value >= 0, got {}", max_diff_s);
  if (!(rpe_delta > 0) || !std::isfinite(rpe_delta)) return fmt::format("rpe_delta must be > 0, got {}", rpe_delta);
  if (rpe_unit == RpeUnit::kFrames && rpe_delta != std::floor(rpe_delta))
    return fmt::format("rpe_delta must be a whole number of frames, got {}", rpe_delta);
  if (!(rpe_rel_tol >= 0)) return fmt::format("rpe_rel_tol must be >= 0, got {}", rpe_rel_tol);
  return "";
}

MatchedTrajectories AssociateAndAlign(const Trajectory& est, const Trajectory& gt, const EvalOptions& opt) {
  const std::string err = opt.Check();
  if (!err.empty()) throw ConfigError("eval options: " + err);
  MatchedTrajectories m;
  m.association = Associate(est, gt, opt.max_diff_s);
  Trajectory est_sel;
  SelectAssociated(est, gt, m.association, &est_sel, &m.gt);
  m.alignment = Align(est_sel, m.gt, opt.alignment);
  m.est = ApplyAlignment(m.alignment, est_sel);
  return m;
}

std::vector<double> AbsoluteTranslationErrors(const Trajectory& est, const Trajectory& gt) {
  if (est.size() != gt.size()) throw DataError("ATE: trajectories must have the same number of poses");
  std::vector<double> e;
  e.reserve(est.size());
  for (size_t i = 0; i < est.size(); ++i) e.push_back((est[i].T_W_B.t() - gt[i].T_W_B.t()).norm());
  return e;
}

std::vector<std::pair<int, int>> RpePairs(const Trajectory& est, double delta, RpeUnit unit) {
  std::vector<int> ids;
  if (unit == RpeUnit::kFrames) {
    const int d = static_cast<int>(delta);
    for (int i = 0; i < static_cast<int>(est.size()); i += d) ids.push_back(i);
  } else {
    double path = 0;
    for (size_t i = 0; i < est.size(); ++i) {
      if (i > 0) path += (est[i].T_W_B.t() - est[i - 1].T_W_B.t()).norm();
      if (path >= delta) {
        ids.push_back(static_cast<int>(i));
        path = 0;
      }
    }
  }
  std::vector<std::pair<int, int>> pairs;
  for (size_t k = 1; k < ids.size(); ++k) pairs.emplace_back(ids[k - 1], ids[k]);
  return pairs;
}

std::vector<double> RelativeTranslationErrors(const Trajectory& est, const Trajectory& gt,
                                              const std::vector<std::pair<int, int>>& pairs) {
  if (est.size() != gt.size()) throw DataError("RPE: trajectories must have the same number of poses");
  std::vector<double> e;
  e.reserve(pairs.size());
  for (const auto& [i, j] : pairs) {
    const SE3 Q = gt[static_cast<size_t>(i)].T_W_B.Inverse() * gt[static_cast<size_t>(j)].T_W_B;
    const SE3 P = est[static_cast<size_t>(i)].T_W_B.Inverse() * est[static_cast<size_t>(j)].T_W_B;
    e.push_back((Q.Inverse() * P).t().norm());
  }
  return e;
}

double RotationAngleDeg(const Quat& q) {
  const Quat n = q.normalized();
  return 2.0 * std::atan2(n.vec().norm(), std::abs(n.w())) * 180.0 / M_PI;
}

std::vector<double> AbsoluteRotationErrorsDeg(const Trajectory& est, const Trajectory& gt) {
  if (est.size() != gt.size()) throw DataError("ATE: trajectories must have the same number of poses");
  std::vector<double> e;
  e.reserve(est.size());
  for (size_t i = 0; i < est.size(); ++i) e.push_back(RotationAngleDeg(gt[i].T_W_B.so3().conjugate() * est[i].T_W_B.so3()));
  return e;
}

std::vector<double> RelativeRotationErrorsDeg(const Trajectory& est, const Trajectory& gt,
                                              const std::vector<std::pair<int, int>>& pairs) {
  if (est.size() != gt.size()) throw DataError("RPE: trajectories must have the same number of poses");
  std::vector<double> e;
  e.reserve(pairs.size());
  for (const auto& [i, j] : pairs) {
    const Quat Q = gt[static_cast<size_t>(i)].T_W_B.so3().conjugate() * gt[static_cast<size_t>(j)].T_W_B.so3();
    const Quat P = est[static_cast<size_t>(i)].T_W_B.so3().conjugate() * est[static_cast<size_t>(j)].T_W_B.so3();
    e.push_back(RotationAngleDeg(Q.conjugate() * P));
  }
  return e;
}

AteResult ComputeAte(const Trajectory& est, const Trajectory& gt, const EvalOptions& opt) {
  AteResult r;
  r.matched = AssociateAndAlign(est, gt, opt);
  r.errors = AbsoluteTranslationErrors(r.matched.est, r.matched.gt);
  r.stats = ComputeStats(r.errors);
  r.rot_errors_deg = AbsoluteRotationErrorsDeg(r.matched.est, r.matched.gt);
  r.rot_stats = ComputeStats(r.rot_errors_deg);
  return r;
}

RpeResult ComputeRpe(const MatchedTrajectories& matched, const EvalOptions& opt) {
  RpeResult r;
  r.pairs = RpePairs(matched.est, opt.rpe_delta, opt.rpe_unit);
  r.errors = RelativeTranslationErrors(matched.est, matched.gt, r.pairs);
  r.stats = ComputeStats(r.errors);
  r.rot_errors_deg = RelativeRotationErrorsDeg(matched.est, matched.gt, r.pairs);
  r.rot_stats = ComputeStats(r.rot_errors_deg);
  return r;
}

RpeResult ComputeRpe(const Trajectory& est, const Trajectory& gt, const EvalOptions& opt) {
  return ComputeRpe(AssociateAndAlign(est, gt, opt), opt);
}

EvalResult Evaluate(const Trajectory& est, const Trajectory& gt, const EvalOptions& opt) {
  EvalResult r;
  r.options = opt;
  r.num_est = static_cast<int>(est.size());
  r.num_gt = static_cast<int>(gt.size());
  r.ate = ComputeAte(est, gt, opt);
  r.rpe = ComputeRpe(r.ate.matched, opt);
  return r;
}

}  // namespace dkvins::eval
