// ATE (evo APE) and RPE of an estimate against ground truth: translation parts in metres and
// rotation parts in degrees (evo `-r angle_deg`).
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "core/trajectory.h"
#include "eval/alignment.h"
#include "eval/association.h"
#include "eval/error_stats.h"

namespace dkvins::eval {

enum class RpeUnit { kFrames, kMeters };
std::string ToString(RpeUnit u);           // "frames", "m"
RpeUnit ParseRpeUnit(const std::string& s);  // "frames"/"f" or "m"/"meters"; throws ConfigError

struct EvalOptions {
  Alignment alignment = Alignment::kSE3;  // evo: -a (kSE3), -a --correct_scale (kSim3)
  double max_diff_s = 0.01;               // evo --t_max_diff
  double rpe_delta = 1.0;                 // evo --delta
  RpeUnit rpe_unit = RpeUnit::kFrames;    // evo --delta_unit f / m
  double rpe_rel_tol = 0.1;               // evo rel_delta_tol (only used with all pairs)
  std::string Check() const;              // empty when valid
};
using AteOptions = EvalOptions;
using RpeOptions = EvalOptions;

// Associated and aligned poses: est[k] (aligned) and gt[k] share the stamp of pair k.
struct MatchedTrajectories {
  Association association;
  AlignResult alignment;
  Trajectory est;  // aligned
  Trajectory gt;
};
MatchedTrajectories AssociateAndAlign(const Trajectory& est, const Trajectory& gt, const EvalOptions& opt);

// Per-pose position errors |p_est - p_gt| of equally long, associated trajectories.
std::vector<double> AbsoluteTranslationErrors(const Trajectory& est, const Trajectory& gt);

// Index pairs (i, j) over the associated poses, evo's consecutive-pair mode (all_pairs off),
// chosen on the (aligned) estimate: frames: i = 0, d, 2d, ... ; metres: the poses where the
// path length accumulated since the previous chosen pose reaches delta, consecutive ones paired
// (the first chosen pose is the first with accumulated path >= delta, not pose 0).
std::vector<std::pair<int, int>> RpePairs(const Trajectory& est, double delta, RpeUnit unit);

// |trans((Q_i^-1 Q_j)^-1 (P_i^-1 P_j))| for each pair, Q = gt, P = est (TUM RGB-D RPE).
std::vector<double> RelativeTranslationErrors(const Trajectory& est, const Trajectory& gt,
                                              const std::vector<std::pair<int, int>>& pairs);

// Rotation angle in degrees of Q^-1 P per associated pose (evo APE -r angle_deg).
std::vector<double> AbsoluteRotationErrorsDeg(const Trajectory& est, const Trajectory& gt);
// Rotation angle in degrees of (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) per pair (evo RPE -r angle_deg).
std::vector<double> RelativeRotationErrorsDeg(const Trajectory& est, const Trajectory& gt,
                                              const std::vector<std::pair<int, int>>& pairs);
// Rotation angle of q in degrees, in [0, 180] (accurate near 0).
double RotationAngleDeg(const Quat& q);

struct AteResult {
  ErrorStats stats;
  std::vector<double> errors;  // per associated pose [m]
  ErrorStats rot_stats;        // rotation part [deg]
  std::vector<double> rot_errors_deg;
  MatchedTrajectories matched;
};
struct RpeResult {
  ErrorStats stats;
  std::vector<double> errors;  // per pair [m]
  ErrorStats rot_stats;        // rotation part [deg]
  std::vector<double> rot_errors_deg;
  std::vector<std::pair<int, int>> pairs;
};
struct EvalResult {
  EvalOptions options;
  int num_est = 0, num_gt = 0;
  AteResult ate;
  RpeResult rpe;
};

// Associate, align, then errors; throws DataError when too little associates.
AteResult ComputeAte(const Trajectory& est, const Trajectory& gt, const EvalOptions& opt);
// RPE on already associated + aligned poses (as evo_rpe does after its sync/alignment).
// Pairs empty (count 0) when the delta is longer than the trajectory.
RpeResult ComputeRpe(const MatchedTrajectories& matched, const EvalOptions& opt);
// Associates and aligns first.
RpeResult ComputeRpe(const Trajectory& est, const Trajectory& gt, const EvalOptions& opt);
EvalResult Evaluate(const Trajectory& est, const Trajectory& gt, const EvalOptions& opt);

}  // namespace dkvins::eval
