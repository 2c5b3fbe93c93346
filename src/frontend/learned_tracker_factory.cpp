// Learned front-ends (issues 4 and 5): a LearnedExtractor over the exported keypoint model and
// NN or LightGlue matchers, assembled into a MatchingTracker.
#include <algorithm>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "frontend/learned_extractor.h"
#include "frontend/learned_memory.h"
#include "frontend/lightglue_matcher.h"
#include "frontend/matching_tracker.h"
#include "frontend/nn_matcher.h"
#include "frontend/tracker_factories.h"
#include "learned/torch_model.h"

namespace dkvins::frontend {
namespace {

learned::TorchModelOptions TorchOptions(const LearnedOptions& l) {
  learned::TorchModelOptions o;
  o.device = l.device;
  o.threads = l.threads;
  return o;
}

// The model path, or a one-line ConfigError that says where it was looked for (each folder once)
// and the one command that makes it; the DISK weights and the official LightGlue weights cannot
// be produced from the shipped data: scripts/fetch_models.sh downloads them.
std::string FindModel(const LearnedOptions& l, const std::string& file) {
  try {
    return learned::ResolveModelFile(l.model_dir, file);
  } catch (const ConfigError&) {
    std::vector<std::string> dirs;
    std::error_code ec;
    for (const auto& d : learned::ModelSearchDirs(l.model_dir)) {
      const std::string c = std::filesystem::weakly_canonical(d, ec).string();
      if (std::find(dirs.begin(), dirs.end(), c) == dirs.end()) dirs.push_back(c);
      if (!l.model_dir.empty()) break;  // an explicit model_dir is the only place looked in
    }
    std::string where;
    for (const auto& d : dirs) where += (where.empty() ? "" : ", ") + d;
    if (file == "disk.pt" || file.rfind("lightglue-", 0) == 0)
      throw ConfigError("frontend: model '" + file + "' not found in " + where +
                        "; its weights are not shipped: run scripts/fetch_models.sh, then `cmake --build build --target models`");
    throw ConfigError("frontend: model '" + file + "' not found in " + where +
                      "; make it with `cmake --build build --target models`");
  }
}

void CheckOptions(const FrontendOptions& options) {
  if (std::string e = options.learned.Check(); !e.empty()) throw ConfigError("frontend: " + e);
}

}  // namespace

std::unique_ptr<FeatureExtractor> MakeLearnedExtractor(const FrontendOptions& options) {
  CheckOptions(options);
  const LearnedOptions& l = options.learned;
  const std::string file = ExtractorModelFile(options.tracker, l.variant);
  auto model = std::make_shared<const learned::KeypointModel>(FindModel(l, file), TorchOptions(l));
  // Before the first forward pass; see learned_memory.h.
  if (!SetLargeBlockMmapThreshold(static_cast<std::size_t>(l.mmap_threshold_kb) << 10))
    spdlog::warn("frontend: learned.mmap_threshold_kb has no effect with this C library");
  LearnedExtractorOptions eo;
  eo.name = file.substr(0, file.size() - 3);  // "xfeat", "aliked-n16", "disk"
  eo.score_threshold = l.score_threshold;
  eo.candidate_factor = l.candidate_factor;
  eo.grid_cell_px = l.grid_cell_px;
  eo.min_score_ratio = l.min_score_ratio;
  eo.input_scale = l.input_scale;
  // XFeat's keypoints lie on the pixel grid and its score map is a probability heat; ALIKED
  // refines in its model; DISK's score map is logits (a soft-argmax would need their softmax).
  if (options.tracker == "xfeat") eo.subpixel_radius = l.subpixel_radius;
  return std::make_unique<LearnedExtractor>(std::move(model), eo);
}

std::unique_ptr<Tracker> MakeLearnedTracker(const FrontendOptions& options, const CameraCalibration& cam0,
                                            const CameraCalibration* cam1) {
  CheckOptions(options);
  const LearnedOptions& l = options.learned;
  auto extractor = MakeLearnedExtractor(options);
  std::unique_ptr<DescriptorMatcher> temporal, stereo;
  if (l.matcher == "lightglue") {
    const std::string file = LightGlueModelFile(options.tracker);
    auto model = std::make_shared<const learned::LightGlueModel>(FindModel(l, file), TorchOptions(l));
    learned::LightGlueParams p;
    p.depth_confidence = l.depth_confidence;
    p.width_confidence = l.width_confidence;
    p.filter_threshold = l.filter_threshold;
    const std::string name = file.substr(0, file.size() - 3);
    temporal = std::make_unique<LightGlueMatcher>(model, p, name);
    stereo = std::make_unique<LightGlueMatcher>(model, p, name);
  } else {
    NnMatcherOptions nn;
    nn.max_distance = l.nn_max_distance;
    nn.ratio = l.nn_ratio;
    temporal = std::make_unique<NnMatcher>(nn);
    stereo = std::make_unique<NnMatcher>(nn);
  }
  // The learned budget (learned.max_keypoints) is what MatchingTracker extracts per image.
  FrontendOptions o = options;
  o.match_candidates = l.max_keypoints;
  return std::make_unique<MatchingTracker>(o, cam0, cam1, std::move(extractor), std::move(temporal),
                                           std::move(stereo));
}

}  // namespace dkvins::frontend
