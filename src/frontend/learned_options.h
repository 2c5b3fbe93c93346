// Options of the learned front-ends (XFeat, ALIKED, DISK) and their matchers (NN, LightGlue).
#pragma once
#include <string>

#include <yaml-cpp/yaml.h>

#include "core/config.h"
#include "core/option_fields.h"

namespace dkvins::frontend {

struct LearnedOptions {
  std::string variant = "";     // model variant: ALIKED "t16" | "n16" | "n32" ("" = n16); XFeat/DISK: ""
  std::string model_dir = "";   // exported TorchScript models; "" = $DKVINS_MODEL_DIR, <exe dir>/models,
                                // <build>/models (first that has the file)
  std::string device = "cpu";   // "cpu" or "cuda"
  int threads = 0;              // LibTorch intra-op threads (process-wide); 0 = LibTorch's default
  int max_keypoints = 512;      // detection budget per image
  double score_threshold = 0.0; // keypoints with a lower score are dropped
  int candidate_factor = 4;     // the model proposes candidate_factor x budget, the grid keeps the budget
  int grid_cell_px = 64;        // bucketing cell side that spreads the budget over the image
  // Candidates weaker than this fraction of the budget-th strongest do not fill the grid (nor
  // replace masked ones): 0 = all may (see LearnedExtractor). 0.9 makes the raw stereo matches
  // much more accurate (tests/learned/stereo_real_test.cpp) but leaves the tracker, which masks
  // around its tracks, 30 % fewer XFeat features per frame (bench-frontend), hence off.
  double min_score_ratio = 0.0;
  // Soft-argmax window radius (px) refining XFeat's pixel-grid keypoints on its heat map; 0 = off.
  // Not applied to ALIKED (its model refines already) nor DISK (its score map is logits).
  int subpixel_radius = 2;
  // The network runs on the image resized by this factor, in (0, 1]; keypoints are returned in
  // full-resolution pixels (LearnedExtractorOptions::input_scale). 1 = full resolution.
  double input_scale = 1.0;
  // Allocations from this size (KiB) on are mmapped and go back to the OS on free, so that the
  // network's activations do not stay in the heap (learned_memory.h; process-wide, set when the
  // model is loaded). 0 = leave the process's malloc settings (core/heap_tuning.h) as they are.
  int mmap_threshold_kb = 8192;
  std::string matcher = "nn";   // "nn" (mutual nearest neighbour) or "lightglue"
  // L2 bound on unit descriptors for NN matches (0.6 = cosine >= 0.82, the XFeat authors' bound
  // for unconstrained matching). The tracker matches stereo inside the 1 px epipolar band and
  // temporal matches go through RANSAC, so it keeps the loose 1.0 (cosine >= 0.5): with 0.6 it
  // found a third fewer XFeat stereo matches (bench-frontend on the micro slice).
  double nn_max_distance = 1.0;
  double nn_ratio = 1.0;        // ratio test (1 = off)
  // LightGlue (Lindenberger et al. 2023, sec. 3.3): adaptive depth / width and the match filter.
  double depth_confidence = 0.95;  // early exit threshold; -1 = always run all layers
  double width_confidence = 0.99;  // point pruning threshold; -1 = never prune
  double filter_threshold = 0.1;   // minimum match score
  // Skipping temporal RANSAC with LightGlue: frontend.skip_ransac_for_learned_matcher.
  // Right observations on descriptor frames (MatchingTracker): "descriptor" matches keypoints
  // detected in the right image (refine_lk then moves them by LK); "lk" follows each left point
  // into the right image by LK, as between descriptor frames and as the KLT tracker does (no
  // network on the right image); "seeded" matches by descriptor and starts that LK at the match.
  std::string stereo_matching = "descriptor";

  // The one list of the YAML keys (core/option_fields.h).
  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("variant", &o.variant);
    v("model_dir", &o.model_dir);
    v("device", &o.device);
    v("threads", &o.threads);
    v("max_keypoints", &o.max_keypoints);
    v("score_threshold", &o.score_threshold);
    v("candidate_factor", &o.candidate_factor);
    v("grid_cell_px", &o.grid_cell_px);
    v("subpixel_radius", &o.subpixel_radius);
    v("input_scale", &o.input_scale);
    v("mmap_threshold_kb", &o.mmap_threshold_kb);
    v("min_score_ratio", &o.min_score_ratio);
    v("matcher", &o.matcher);
    v("nn_max_distance", &o.nn_max_distance);
    v("nn_ratio", &o.nn_ratio);
    v("depth_confidence", &o.depth_confidence);
    v("width_confidence", &o.width_confidence);
    v("filter_threshold", &o.filter_threshold);
    v("stereo_matching", &o.stereo_matching);
  }

  std::string Check() const;  // "" when valid
  void Load(const ConfigNode& n);
  void Save(YAML::Node& n) const;
  bool operator==(const LearnedOptions& o) const;
};

// Model files (in the model dir) for a learned tracker name ("xfeat", "aliked", "disk").
// Throw ConfigError for an unknown tracker or a variant the tracker does not have.
std::string ResolvedVariant(const std::string& tracker, const std::string& variant);  // "n16" for aliked + ""
std::string ExtractorModelFile(const std::string& tracker, const std::string& variant);
std::string LightGlueModelFile(const std::string& tracker);

}  // namespace dkvins::frontend
