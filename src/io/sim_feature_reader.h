// Reader for the feature-level simulation log (`dkvins sim --features-only`):
//   mav0/features0/data.csv  "#timestamp [ns],id,u0,v0,x0,y0,has_right,u1,v1,x1,y1,track_length"
// One row per observation; consecutive rows with the same timestamp form one frame.
// Malformed rows (wrong column count, junk, NaN/Inf, has_right not 0/1, track_length < 1) and
// rows whose timestamp goes back in time are skipped with a warning "file:line: ..." in `diag`
// (a frame only gets rows with one stamp, so a repeated earlier stamp cannot re-open a frame).
// Throws DataError when the file cannot be opened.
#pragma once
#include <string>
#include <vector>

#include "core/diagnostics.h"
#include "core/feature_frame.h"

namespace dkvins::io {

std::vector<FeatureFrame> ReadSimFeatureCsv(const std::string& path, Diagnostics* diag);

}  // namespace dkvins::io
