#include "map/trainer.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "map/rasterizer.h"

namespace dkvins::map {

std::string TrainOptions::Check() const {
  if (iterations < 0) return "iterations must be >= 0";
  for (double lr : {lr_mean_init, lr_mean_final, lr_log_scale, lr_rotation, lr_opacity, lr_colour, lr_sh_rest,
                    lr_exposure})
    if (!(lr >= 0)) return "learning rates must be >= 0";
  if (sh_band_every < 0) return "sh_band_every must be >= 0";
  if (!(isotropy_weight >= 0)) return "isotropy_weight must be >= 0";
  if (densify_every < 1) return "densify_every must be >= 1";
  if (std::string e = densify.Check(); !e.empty()) return e;
  if (std::string e = loss.Check(); !e.empty()) return e;
  if (std::string e = pose.Check(); !e.empty()) return e;
  return raster.Check();
}

Image ApplyExposure(const Image& image, const Exposure& e) {
  Image out = image;
  const double gain = std::exp(e.log_gain);
  for (double& v : out.data) v = gain * v + e.bias;
  return out;
}

double IsotropyLoss(const GaussianSet& set, double weight, std::vector<GaussianGrad>* grads,
                    const std::vector<bool>& active) {
  const size_t n = active.empty() ? set.size() : static_cast<size_t>(std::count(active.begin(), active.end(), true));
  if (weight <= 0 || n == 0) return 0.0;
  const double norm = weight / double(n);
  double loss = 0;
  for (size_t i = 0; i < set.size(); ++i) {
    if (!active.empty() && !active[i]) continue;
    const Vec3 s = set.gaussians[i].scale();
    const double mean = s.mean();
    Vec3 sign;
    for (int j = 0; j < 3; ++j) {
      loss += std::abs(s[j] - mean);
      sign[j] = s[j] > mean ? 1.0 : (s[j] < mean ? -1.0 : 0.0);
    }
    if (!grads) continue;
    const double sign_mean = sign.mean();
    for (int j = 0; j < 3; ++j) (*grads)[i][kLogScale + j] += norm * (sign[j] - sign_mean) * s[j];
  }
  return loss * norm;
}

Trainer::Trainer(GaussianSet* set, const std::vector<TrainingView>* views, int num_exposures, double scene_extent,
                 const TrainOptions& options)
    : set_(set),
      views_(views),
      extent_(scene_extent),
      o_(options),
      exposures_(std::max(1, num_exposures)),
      exposure_adam_(2 * exposures_.size()),
      poses_(views->size(), options.pose),
      rng_(options.seed) {
  if (const std::string err = o_.Check(); !err.empty()) throw ConfigError("map training options: " + err);
  if (!(scene_extent > 0)) throw ConfigError("map training: scene extent must be > 0");
  SyncWithSet();
}

void Trainer::SetExposures(const std::vector<Exposure>& exposures) {
  if (exposures.size() != exposures_.size())
    throw Error("map training: " + std::to_string(exposures.size()) + " exposures for " +
                std::to_string(exposures_.size()) + " slots");
  exposures_ = exposures;
}

void Trainer::SyncWithSet() {
  if (adam_.rest_stride() != static_cast<size_t>(set_->RestStride())) adam_.SetRestStride(set_->RestStride());
  adam_.Resize(set_->size());
  if (stats_.grad_sum.size() != set_->size()) {
    stats_.grad_sum.resize(set_->size(), 0.0);
    stats_.count.resize(set_->size(), 0);
  }
}

std::array<double, kNumParams> Trainer::LearningRates() const {
  const double t = o_.iterations > 0 ? std::min(1.0, double(iteration_) / o_.iterations) : 1.0;
  const double a = o_.lr_mean_init, b = o_.lr_mean_final;
  const double lr_mean = extent_ * (a > 0 && b > 0 ? std::exp((1 - t) * std::log(a) + t * std::log(b)) : (1 - t) * a + t * b);
  std::array<double, kNumParams> lr{};
  for (int k = 0; k < 3; ++k) {
    lr[kMean + k] = lr_mean;
    lr[kLogScale + k] = o_.lr_log_scale;
    lr[kColour + k] = o_.lr_colour;
  }
  for (int k = 0; k < 4; ++k) lr[kRotation + k] = o_.lr_rotation;
  lr[kOpacity] = o_.lr_opacity;
  return lr;
}

int Trainer::ActiveShDegree() const {
  if (o_.sh_band_every == 0) return set_->sh_degree;
  return std::min(set_->sh_degree, iteration_ / o_.sh_band_every);
}

double ExposedLoss(const Image& render, const Exposure& e, const Image& target, const LossOptions& options,
                   Image* dL_drender, double* g_log_gain, double* g_bias) {
  const Image out = ApplyExposure(render, e);
  Image dL_dout;
  const double loss = PhotometricLoss(out, target, options, &dL_dout);
  const double gain = std::exp(e.log_gain);
  *g_log_gain = 0;
  *g_bias = 0;
  *dL_drender = dL_dout;
  for (size_t i = 0; i < dL_dout.data.size(); ++i) {
    *g_log_gain += dL_dout.data[i] * gain * render.data[i];
    *g_bias += dL_dout.data[i];
    dL_drender->data[i] *= gain;
  }
  return loss;
}

SE3 Trainer::TrainedPose(int view) const {
  const SE3& vio = views_->at(view).view.T_C_W;
  return o_.pose.enabled && static_cast<size_t>(view) < poses_.size() ? poses_.Corrected(view, vio) : vio;
}

double Trainer::Step(int view_index) {
  const TrainingView& tv = views_->at(view_index);
  if (tv.exposure < 0 || tv.exposure >= static_cast<int>(exposures_.size()))
    throw Error("map training: view " + std::to_string(view_index) + " has exposure slot out of range");
  const Exposure& e = exposures_[tv.exposure];
  if (poses_.size() < views_->size()) poses_.Resize(views_->size());  // views added since (live map)
  View view = tv.view;
  view.T_C_W = TrainedPose(view_index);
  if (adam_.rest_stride() != static_cast<size_t>(set_->RestStride())) SyncWithSet();  // degree set after construction
  const RenderResult r = Render(*set_, view, o_.raster);
  Image dL_dimage;
  double g_log_gain = 0, g_bias = 0;
  const double loss = ExposedLoss(r.image, e, tv.target, o_.loss, &dL_dimage, &g_log_gain, &g_bias);
  const bool refine_pose = o_.pose.enabled && iteration_ >= o_.pose.start_iteration;
  RenderGradients g = RenderBackward(*set_, view, o_.raster, r, dL_dimage, refine_pose);
  IsotropyLoss(*set_, o_.isotropy_weight, &g.params, g.visible);
  adam_.Step(g.params, g.visible, LearningRates(), set_,
             {set_->sh_degree > 0 ? &g.sh_rest : nullptr, o_.lr_sh_rest, ShRestPerChannel(ActiveShDegree())});
  if (refine_pose)
    poses_.Step(view_index, g.pose, o_.iterations > 0 ? double(iteration_) / o_.iterations : 1.0);
  if (o_.optimize_exposure) {
    std::vector<double> x(2 * exposures_.size()), grad(x.size(), 0.0);
    for (size_t k = 0; k < exposures_.size(); ++k) {
      x[2 * k] = exposures_[k].log_gain;
      x[2 * k + 1] = exposures_[k].bias;
    }
    const size_t s = static_cast<size_t>(tv.exposure);
    grad[2 * s] = g_log_gain;
    grad[2 * s + 1] = g_bias;
    exposure_adam_.Step({2 * s, 2 * s + 1}, grad, o_.lr_exposure, &x);
    exposures_[s] = {x[2 * s], x[2 * s + 1]};
  }
  stats_.Add(g.uv_norm, g.visible);
  ++iteration_;
  if (iteration_ >= o_.densify_from && iteration_ <= o_.densify_until && iteration_ % o_.densify_every == 0) {
    const DensifyResult d = DensifyAndPrune(o_.densify, extent_, &rng_, &stats_, set_, &adam_);
    densify_totals_.cloned += d.cloned;
    densify_totals_.split += d.split;
    densify_totals_.pruned += d.pruned;
  }
  return loss;
}

void Trainer::Train(const std::function<void(const TrainProgress&)>& progress) {
  if (views_->empty()) throw Error("map training: no training views");
  std::vector<int> order;
  for (int it = 0; it < o_.iterations; ++it) {
    if (order.empty()) {
      order.resize(views_->size());
      std::iota(order.begin(), order.end(), 0);
      std::shuffle(order.begin(), order.end(), rng_);
    }
    const int v = order.back();
    order.pop_back();
    const double loss = Step(v);
    if (progress) progress({iteration_, loss, set_->size()});
  }
}

}  // namespace dkvins::map
