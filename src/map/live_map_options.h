// The `map:` block of a run config (dkvins run with map.enabled: true): the Gaussian-splat map
// trained on a background thread from the keyframes while tracking runs (live_mapper.h).
#pragma once
#include <string>

#include "core/option_fields.h"

namespace dkvins::map {

struct LiveMapOptions {
  bool enabled = false;
  double scale = 0.5;               // image scale of the map's rectified camera
  int keyframe_stride = 4;          // map every N-th keyframe
  int recent_keyframes = 8;         // half the steps train on the newest N mapped keyframes
  int final_iterations = 300;       // steps after the run (loop-corrected poses), before map.ply
  int queue_capacity = 8;           // keyframes waiting for the mapper; more are dropped (counted)
  int max_keyframes = 2000;         // mapped keyframes at most (exposure slots)
  int threads = 1;                  // rasterizer threads of the mapper
  int nice = 10;                    // the mapper thread's niceness: it takes what tracking leaves
  // SCHED_IDLE for the mapper thread (Linux): it runs only on CPU time no other thread wants, where
  // nice 10 still takes ~10 % of a core it shares with tracking (CFS weights 110 against 1024).
  bool idle_priority = true;
  int grid_step = 3;                // seeding (seeding.h)
  double seed_size = 0.25;
  double dilation = 0.1;            // px^2 (raster_options.h)
  double scene_extent_m = 3.0;      // scales the mean learning rate and densification sizes
  int sh_degree = 0;                // view-dependent colour, SH degree 0..3 (docs/map.md)
  // After the run, with a loop correction: every 8th frame of trajectory_loop that was not mapped
  // is scored on the revisited part (docs/map.md) before the correction, after moving, after the
  // final iterations, and after the same iterations without the correction (on a copy: twice the
  // final steps). Off by default: it loads ~100 frames and renders each four times.
  bool loop_evaluation = false;

  template <class Self, class V>
  static void VisitFields(Self& o, V& v) {
    v("enabled", &o.enabled);
    v("scale", &o.scale);
    v("keyframe_stride", &o.keyframe_stride);
    v("recent_keyframes", &o.recent_keyframes);
    v("final_iterations", &o.final_iterations);
    v("queue_capacity", &o.queue_capacity);
    v("max_keyframes", &o.max_keyframes);
    v("threads", &o.threads);
    v("nice", &o.nice);
    v("idle_priority", &o.idle_priority);
    v("grid_step", &o.grid_step);
    v("seed_size", &o.seed_size);
    v("dilation", &o.dilation);
    v("scene_extent_m", &o.scene_extent_m);
    v("sh_degree", &o.sh_degree);
    v("loop_evaluation", &o.loop_evaluation);
  }
  std::string Check() const;  // "" when valid
  void Load(const ConfigNode& n) { LoadFields(n, this); }  // SystemConfig::Check checks it
  void Save(YAML::Node& n) const { SaveFields(*this, n); }
  bool operator==(const LiveMapOptions& o) const { return FieldsEqual(*this, o); }
};

}  // namespace dkvins::map
