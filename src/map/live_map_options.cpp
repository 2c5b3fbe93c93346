#include "map/live_map_options.h"

namespace dkvins::map {

std::string LiveMapOptions::Check() const {
  if (!(scale > 0 && scale <= 1)) return "scale must be in (0, 1]";
  if (keyframe_stride < 1 || recent_keyframes < 1 || queue_capacity < 1 || max_keyframes < 1 || threads < 1)
    return "keyframe_stride, recent_keyframes, queue_capacity, max_keyframes and threads must be >= 1";
  if (final_iterations < 0) return "final_iterations must be >= 0";
  if (nice < 0 || nice > 19) return "nice must be in [0, 19]";
  if (grid_step < 1) return "grid_step must be >= 1";
  if (sh_degree < 0 || sh_degree > 3) return "sh_degree must be in [0, 3]";
  if (!(seed_size > 0) || !(dilation >= 0) || !(scene_extent_m > 0))
    return "seed_size and scene_extent_m must be > 0, dilation >= 0";
  return "";
}

}  // namespace dkvins::map
