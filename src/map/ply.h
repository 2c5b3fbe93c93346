// The standard 3DGS PLY layout (what the reference implementation writes and common splat
// viewers, gaussian-splats-3d included, read): binary little-endian floats
//   x y z  nx ny nz  f_dc_0 f_dc_1 f_dc_2  f_rest_0 .. f_rest_{3((d+1)^2-1)-1}  opacity
//   scale_0 scale_1 scale_2  rot_0 rot_1 rot_2 rot_3
// with colour = 0.5 + C0 f_dc (C0 = 0.28209479, SH band 0), opacity as its logit, log scales
// and the quaternion (w, x, y, z). f_rest holds the SH bands >= 1 (spherical_harmonics.h),
// channel-major: the K = (d+1)^2 - 1 coefficients of channel 0 (red), then channel 1, then 2;
// degree 0 writes none. Grey sets write their intensity in all three f_dc and their one
// channel's f_rest in all three channels (a viewer shows the grey map as grey). The reader takes
// the degree from the number of f_rest properties (0, 9, 24 or 45; anything else is an error).
#pragma once
#include <string>

#include "map/gaussian_set.h"

namespace dkvins::map {

inline constexpr double kShC0 = 0.28209479177387814;

void WritePly(const std::string& path, const GaussianSet& set);  // throws DataError
// Reads a file in that layout as an RGB set (channels = 3, or 1 when every Gaussian's three
// channels are equal, f_dc and f_rest), with sh_degree from its f_rest count.
GaussianSet ReadPly(const std::string& path);  // throws DataError naming the file and what is wrong

}  // namespace dkvins::map
