// Coloured point clouds as PLY (OUT/landmarks.ply): one `vertex` element with float x y z [m,
// world frame] and uchar red green blue. Written binary_little_endian through the atomic writer
// (DataError naming the path on failure).
//
// The reader takes what other tools write for such clouds: format ascii or binary_little_endian,
// a vertex element whose properties include x y z (float or double) and optionally red green blue
// (uchar); other vertex properties (scalar, any PLY type) are skipped; elements after `vertex`
// are ignored. Anything else (big endian, list properties in vertex, a truncated body, a bad
// number) is a DataError naming the file and what is wrong.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/types.h"

namespace dkvins::io {

struct ColoredPoint {
  Vec3 p_W = Vec3::Zero();
  std::uint8_t r = 0, g = 0, b = 0;
};

void WriteLandmarkPly(const std::string& path, const std::vector<ColoredPoint>& points);
std::vector<ColoredPoint> ReadLandmarkPly(const std::string& path);

}  // namespace dkvins::io
