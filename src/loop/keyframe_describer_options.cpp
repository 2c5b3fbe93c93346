// KeyframeDescriberOptions::Check in its own file: the config parser (and its fuzzer) need the
// option checks without the describer's OpenCV/front-end code.
#include <fmt/format.h>

#include "loop/keyframe_describer.h"

namespace dkvins::loop {

std::string KeyframeDescriberOptions::Check() const {
  if (extra_fast_corners < 0) return fmt::format("extra_fast_corners must be >= 0, got {}", extra_fast_corners);
  if (fast_threshold < 1 || fast_threshold > 255) return fmt::format("fast_threshold must be in [1, 255], got {}", fast_threshold);
  if (max_extracted_features < 1) return fmt::format("max_extracted_features must be >= 1, got {}", max_extracted_features);
  if (!(associate_radius_px > 0.0)) return fmt::format("associate_radius_px must be > 0, got {}", associate_radius_px);
  return "";
}

}  // namespace dkvins::loop
