// Loop detection for one new keyframe against the database (Galvez-Lopez & Tardos 2012):
//  1. BoW query excluding the most recent keyframes;
//  2. consistency: a candidate needs a score >= min_relative_score of the best one, and either
//     a database neighbour (+-island keyframes) that also scored or a previous query that
//     found a candidate in the same place (temporal consistency);
//  3. geometric verification: Hamming matching restricted by the FeatureVector (direct index),
//     ratio test; a fundamental-matrix RANSAC of the 2D-2D matches (epipolar_check.h) when
//     the PnP side has few 3D points (monocular) or always, per `fundamental`; then PnP RANSAC
//     of the query's 2D points against the candidate's 3D points (or the reverse when the
//     candidate has too few) on the surviving matches, minimum inliers.
// Output: the relative pose T_candidate_query (query body in the candidate's body frame).
#pragma once
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "loop/bow_database.h"
#include "loop/loop_keyframe.h"

namespace dkvins::loop {

// When the fundamental-matrix gate runs: kAuto when the PnP side has fewer than
// 2 * min_inliers matched 3D points (PnP on few, possibly poorly triangulated points).
enum class FundamentalCheck { kAuto, kAlways, kNever };
std::string ToString(FundamentalCheck f);
FundamentalCheck ParseFundamentalCheck(const std::string& s);  // ConfigError

struct LoopDetectorOptions {
  int exclude_recent = 30;          // keyframes before the query that are never candidates
  double min_score = 0.05;          // L1 BoW score
  double min_relative_score = 0.6;  // of the best candidate's score
  int island = 3;                   // neighbourhood for the consistency check
  int max_verify = 3;               // candidates geometrically verified per query
  int fv_levels_up = 2;             // direct-index level for matching
  int max_hamming = 60;             // of 256 bits (scaled for other sizes)
  double ratio = 0.8;               // best / second-best Hamming
  int min_matches = 20;
  int min_inliers = 20;
  double ransac_px = 3.0;           // reprojection threshold
  FundamentalCheck fundamental = FundamentalCheck::kAuto;
  double fundamental_px = 2.0;      // epipolar distance threshold (virtual pinhole pixels)
  double max_translation_m = 3.0;   // a loop between keyframes this far apart is implausible
};

struct LoopMatch {
  int query = 0, candidate = 0;
  Timestamp t_query = 0, t_candidate = 0;
  double score = 0.0;
  int matches = 0, inliers = 0;
  int epipolar_inliers = -1;  // -1: the fundamental gate did not run
  SE3 T_candidate_query;
};

struct DetectionStats {
  int queries = 0, candidates = 0, verified = 0, rejected = 0;
  std::string last_rejection;
  std::map<std::string, int> rejection_reasons;  // by stage: the reason up to its ':'
  std::vector<double> query_ms, verify_ms;  // per query / per verified candidate
};

class LoopDetector {
 public:
  LoopDetector(const LoopDetectorOptions& options, const CameraCalibration& cam0);

  // Queries with `query` (already described, bow/fv set) against the database, whose entries
  // are ids into `keyframes`; then adds the query to the database. Returns a verified loop.
  // Entries >= max_candidate_exclusive are never candidates (recent keyframes).
  std::optional<LoopMatch> Process(const LoopKeyframe& query, const std::vector<LoopKeyframe>& keyframes,
                                   BowDatabase* db, EntryId max_candidate_exclusive);

  // Descriptor matches (query index, candidate index) restricted by the direct index.
  std::vector<std::pair<int, int>> Match(const LoopKeyframe& a, const LoopKeyframe& b) const;
  // Geometric verification of a candidate; nullopt (with the reason) when it fails.
  std::optional<LoopMatch> Verify(const LoopKeyframe& query, const LoopKeyframe& candidate,
                                  std::string* why = nullptr) const;

  const DetectionStats& stats() const { return stats_; }
  const LoopDetectorOptions& options() const { return options_; }

 private:
  // PnP of `a`'s 2D points against `b`'s 3D points: T_Ca_Bb (b's body points into a's camera).
  std::optional<SE3> SolvePnp(const LoopKeyframe& a2d, const LoopKeyframe& b3d,
                              const std::vector<std::pair<int, int>>& ab, int* inliers) const;

  LoopDetectorOptions options_;
  CameraCalibration cam_;
  std::deque<int> recent_candidates_;  // best consistent candidate of recent queries
  DetectionStats stats_;
};

}  // namespace dkvins::loop
