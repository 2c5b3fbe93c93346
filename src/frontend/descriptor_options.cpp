#include "frontend/descriptor_options.h"

#include <cmath>

#include <fmt/format.h>

namespace dkvins::frontend {

std::string DescriptorOptions::Check() const {
  if (orb_features < 1) return fmt::format("descriptor.orb_features must be >= 1, got {}", orb_features);
  if (!(orb_scale_factor > 1.0 && std::isfinite(orb_scale_factor)))
    return fmt::format("descriptor.orb_scale_factor must be > 1, got {}", orb_scale_factor);
  if (orb_levels < 1) return fmt::format("descriptor.orb_levels must be >= 1, got {}", orb_levels);
  if (orb_fast_threshold < 1) return fmt::format("descriptor.orb_fast_threshold must be >= 1, got {}", orb_fast_threshold);
  if (orb_patch_size < 3) return fmt::format("descriptor.orb_patch_size must be >= 3, got {}", orb_patch_size);
  if (orb_wta_k < 2 || orb_wta_k > 4) return fmt::format("descriptor.orb_wta_k must be 2, 3 or 4, got {}", orb_wta_k);
  if (orb_detect_factor < 1 || orb_detect_factor > 32)
    return fmt::format("descriptor.orb_detect_factor must be in [1, 32], got {}", orb_detect_factor);
  if (sift_features < 0) return fmt::format("descriptor.sift_features must be >= 0, got {}", sift_features);
  if (sift_octave_layers < 1)
    return fmt::format("descriptor.sift_octave_layers must be >= 1, got {}", sift_octave_layers);
  if (!(sift_contrast_threshold > 0.0 && std::isfinite(sift_contrast_threshold)))
    return fmt::format("descriptor.sift_contrast_threshold must be > 0, got {}", sift_contrast_threshold);
  if (!(sift_edge_threshold > 0.0 && std::isfinite(sift_edge_threshold)))
    return fmt::format("descriptor.sift_edge_threshold must be > 0, got {}", sift_edge_threshold);
  if (!(sift_sigma > 0.0 && std::isfinite(sift_sigma)))
    return fmt::format("descriptor.sift_sigma must be > 0, got {}", sift_sigma);
  if (!(akaze_threshold > 0.0 && std::isfinite(akaze_threshold)))
    return fmt::format("descriptor.akaze_threshold must be > 0, got {}", akaze_threshold);
  if (akaze_octaves < 1) return fmt::format("descriptor.akaze_octaves must be >= 1, got {}", akaze_octaves);
  if (akaze_octave_layers < 1)
    return fmt::format("descriptor.akaze_octave_layers must be >= 1, got {}", akaze_octave_layers);
  if (bucket_px < 0) return fmt::format("descriptor.bucket_px must be >= 0, got {}", bucket_px);
  if (!(std::isfinite(min_separation_px) && min_separation_px >= 0.0))
    return fmt::format("descriptor.min_separation_px must be a finite number >= 0, got {}", min_separation_px);
  if (!(ratio > 0.0 && ratio <= 1.0)) return fmt::format("descriptor.ratio must be in (0, 1], got {}", ratio);
  return "";
}

void DescriptorOptions::Load(const ConfigNode& n) { LoadFields(n, this); }

void DescriptorOptions::Save(YAML::Node& n) const { SaveFields(*this, n); }

bool DescriptorOptions::operator==(const DescriptorOptions& o) const { return FieldsEqual(*this, o); }

}  // namespace dkvins::frontend
