#include "io/sim_feature_reader.h"

#include <cmath>
#include <fstream>
#include <unordered_set>

#include <fmt/format.h>

#include "core/error.h"
#include "io/text_fields.h"

namespace dkvins::io {

std::vector<FeatureFrame> ReadSimFeatureCsv(const std::string& path, Diagnostics* diag) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open feature file");
  std::vector<FeatureFrame> frames;
  std::unordered_set<FeatureId> ids_in_frame;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = text::Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> f = text::SplitComma(t);
    if (f.size() != 12) {
      diag->Warn(path, n, fmt::format("expected 12 columns, got {}; row skipped", f.size()));
      continue;
    }
    Timestamp stamp, id, has_right, length;
    if (!text::ParseInt64(f[0], &stamp) || !text::ParseInt64(f[1], &id) || id < 0 ||
        !text::ParseInt64(f[6], &has_right) || !text::ParseInt64(f[11], &length)) {
      diag->Warn(path, n, "timestamp, id, has_right or track_length is not a (non-negative) integer; row skipped");
      continue;
    }
    if ((has_right != 0 && has_right != 1) || length < 1 || length > 1'000'000'000) {
      diag->Warn(path, n, fmt::format("has_right {} must be 0/1 and track_length {} >= 1; row skipped", has_right, length));
      continue;
    }
    double v[8];
    const int cols[8] = {2, 3, 4, 5, 7, 8, 9, 10};
    bool ok = true;
    for (int i = 0; i < 8 && ok; ++i) ok = text::ParseDouble(f[static_cast<size_t>(cols[i])], &v[i], true);
    if (!ok) {
      diag->Warn(path, n, "a coordinate is not a finite number; row skipped");
      continue;
    }
    if (!frames.empty() && stamp < frames.back().t) {
      diag->Warn(path, n, fmt::format("timestamp {} is before the previous frame {}; row skipped", stamp, frames.back().t));
      continue;
    }
    if (frames.empty() || stamp != frames.back().t) {
      frames.emplace_back();
      frames.back().t = stamp;
      ids_in_frame.clear();
    }
    if (!ids_in_frame.insert(static_cast<FeatureId>(id)).second) {
      diag->Warn(path, n, fmt::format("feature id {} repeats in frame {}; row skipped", id, stamp));
      continue;
    }
    TrackedFeature tf;
    tf.id = static_cast<FeatureId>(id);
    tf.uv0 = Vec2(v[0], v[1]);
    tf.xy0 = Vec2(v[2], v[3]);
    tf.has_right = has_right == 1;
    tf.uv1 = Vec2(v[4], v[5]);
    tf.xy1 = Vec2(v[6], v[7]);
    tf.track_length = static_cast<int>(length);
    frames.back().features.push_back(tf);
  }
  return frames;
}

}  // namespace dkvins::io
