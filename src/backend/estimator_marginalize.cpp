// Estimator: sliding the window, by marginalizing the oldest frame into the prior or dropping
// the second newest (not a keyframe), and adopting the new prior.
#include "backend/estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_set>

#include "backend/parameter_blocks.h"
#include "backend/reprojection_factors.h"
#include "backend/scaled_block_cost.h"
#include "core/elapsed.h"
#include "core/log.h"

namespace dkvins::backend {

void Estimator::SlideWindow(bool marginalize_old) {
  const auto start = std::chrono::steady_clock::now();
  if (marginalize_old)
    MarginalizeOldest();
  else
    MarginalizeSecondNewest();
  stats_.marginalization_ms.push_back(MsSince(start));
}

// The old prior's information on td, as it enters the new prior, scaled by td_prior_fade: the
// states the prior holds were estimated while td was further from the truth (it starts at td_s),
// and on slow motion td is observable only weakly, so a full memory holds td near its early
// values for tens of seconds (easy, +20 ms: -18.1 ms at 10 s; issue 18). The new visual terms
// enter in full; the fade bounds the memory of td alone (~1 / (1 - fade) keyframes).
std::shared_ptr<const ceres::CostFunction> Estimator::FadedTimeOffset(const Residual& r) const {
  if (!td_in_factors_ || options_.td_prior_fade >= 1.0 || dynamic_cast<const MarginalizationFactor*>(r.cost.get()) == nullptr)
    return r.cost;
  const auto td_at = std::find(r.blocks.begin(), r.blocks.end(), td_);
  if (td_at == r.blocks.end()) return r.cost;
  return std::make_shared<ScaledBlockCost>(r.cost, static_cast<int>(td_at - r.blocks.begin()),
                                           std::sqrt(options_.td_prior_fade));
}

void Estimator::MarginalizeOldest() {
  // 1. Linearize every residual touching frame 0 (and features anchored there) into a prior.
  std::unordered_set<const double*> drop = {frames_[0].pose, frames_[0].sb};
  for (auto& [id, t] : features_.tracks())
    if (t.anchor_key() == frames_[0].key) drop.insert(&t.inv_depth);
  MarginalizationInfo info;
  if (!extrinsics_in_prior_)
    for (const double* ext : ext_) info.SetConstant(ext);
  std::vector<int> idx;
  for (const auto& r : last_residuals_) {
    idx.clear();
    for (size_t b = 0; b < r.blocks.size(); ++b)
      if (drop.count(r.blocks[b])) idx.push_back(static_cast<int>(b));
    if (idx.empty()) continue;
    info.AddResidualBlock(FadedTimeOffset(r), r.loss, r.blocks, idx);
  }
  std::shared_ptr<MarginalizationPrior> prior;
  if (options_.marginalization_prior && info.num_residual_blocks() > 0) {
    try {
      prior = info.Marginalize();
    } catch (const Error& e) {
      spdlog::warn("estimator: marginalization failed ({}); prior dropped", e.what());
    }
  }
  // 2. Shift the window by one frame.
  const CameraPoses before = CurrentCameraPoses();
  const FrameKey leaving = frames_[0].key;
  if (initialized()) {
    finished_.push_back({frames_[0].t_imu, PoseFromBlock(frames_[0].pose)});
    stats_.calibration.td_history.emplace_back(frames_[0].t_imu, td_[0]);
    if (keyframe_data_) finished_data_.push_back(MakeKeyframeData(0, before));
    ++stats_.keyframes;
  }
  frames_.Retire(0);
  frames_[0].pre = nullptr;
  --count_;
  features_.RemoveFrame(leaving, before);
  if (init_prior_key_ == leaving) init_prior_key_ = -1;  // its priors now live in prior_
  AdoptPrior(prior);
}

void Estimator::AdoptPrior(std::shared_ptr<MarginalizationPrior> prior) {
  prior_ = std::move(prior);
  last_residuals_.clear();
}

void Estimator::MarginalizeSecondNewest() {
  const int s = count_ - 2, n = count_ - 1;
  std::shared_ptr<MarginalizationPrior> prior = prior_;
  // Only the prior links the dropped frame's state once its visual terms are discarded.
  if (prior_) {
    const auto& blocks = prior_->parameter_blocks();
    const bool involved = std::find(blocks.begin(), blocks.end(), frames_[s].pose) != blocks.end() ||
                          std::find(blocks.begin(), blocks.end(), frames_[s].sb) != blocks.end();
    if (involved) {
      MarginalizationInfo info;
      std::vector<int> idx;
      for (size_t b = 0; b < blocks.size(); ++b)
        if (blocks[b] == frames_[s].pose || blocks[b] == frames_[s].sb) idx.push_back(static_cast<int>(b));
      info.AddResidualBlock(std::make_shared<MarginalizationFactor>(prior_), nullptr, blocks, idx);
      try {
        prior = info.Marginalize();
      } catch (const Error& e) {
        spdlog::warn("estimator: marginalization failed ({}); prior dropped", e.what());
        prior = nullptr;
      }
    }
  }
  // Merge the two IMU intervals (s-1 -> s -> n) into one.
  if (frames_[s].pre && frames_[n].pre) {
    auto merged = std::make_shared<imu::Preintegration>(frames_[s].pre->bg_lin(), frames_[s].pre->ba_lin(),
                                                        imu_noise_, options_.preintegration);
    merged->Add(frames_[s].pre->samples());
    const auto& second = frames_[n].pre->samples();
    for (size_t i = 1; i < second.size(); ++i) merged->Add(second[i]);
    frames_[n].pre = merged;
  } else if (UsesImu(options_.mode)) {
    frames_[n].pre = nullptr;
  }
  const CameraPoses before = CurrentCameraPoses();
  const FrameKey leaving = frames_[s].key;
  frames_.Retire(s);  // the newest frame, with its addresses, is now frame s
  if (init_prior_key_ == leaving) init_prior_key_ = -1;
  --count_;
  features_.RemoveFrame(leaving, before);
  AdoptPrior(prior);
}

}  // namespace dkvins::backend
