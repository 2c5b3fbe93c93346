#include "map/adam.h"

#include <cmath>

#include "core/error.h"

namespace dkvins::map {

void GaussianAdam::Step(const std::vector<GaussianGrad>& grads, const std::vector<bool>& active,
                        const std::array<double, kNumParams>& lr, GaussianSet* set, const AdamRestStep& rest) {
  if (grads.size() != set->size() || m_.size() != set->size() || active.size() != set->size())
    throw Error("GaussianAdam: gradient, state and set sizes differ");
  const size_t stride = rest.grads ? set->RestStride() : 0;
  if (rest.grads && (stride != rest_stride_ || rest.grads->size() != set->size() * stride))
    throw Error("GaussianAdam: SH gradient and state strides differ");
  const int per_channel = ShRestPerChannel(set->sh_degree);
  for (size_t i = 0; i < set->size(); ++i) {
    if (!active[i]) continue;
    const int t = ++steps_[i];
    const double c1 = 1.0 - std::pow(o_.beta1, t), c2 = 1.0 - std::pow(o_.beta2, t);
    auto& p = set->gaussians[i].p;
    for (int k = 0; k < kNumParams; ++k) {
      const double g = grads[i][k];
      m_[i][k] = o_.beta1 * m_[i][k] + (1 - o_.beta1) * g;
      v_[i][k] = o_.beta2 * v_[i][k] + (1 - o_.beta2) * g * g;
      p[k] -= lr[k] * (m_[i][k] / c1) / (std::sqrt(v_[i][k] / c2) + o_.epsilon);
    }
    if (stride == 0 || rest.active <= 0) continue;
    std::vector<double>& sh = set->gaussians[i].sh_rest;
    if (sh.empty()) sh.assign(stride, 0.0);
    for (int c = 0; c < set->channels; ++c)
      for (int j = 0; j < std::min(rest.active, per_channel); ++j) {
        const size_t k = c * per_channel + j, s = i * stride + k;
        const double g = (*rest.grads)[s];
        m_rest_[s] = o_.beta1 * m_rest_[s] + (1 - o_.beta1) * g;
        v_rest_[s] = o_.beta2 * v_rest_[s] + (1 - o_.beta2) * g * g;
        sh[k] -= rest.lr * (m_rest_[s] / c1) / (std::sqrt(v_rest_[s] / c2) + o_.epsilon);
      }
  }
}

void GaussianAdam::SetRestStride(size_t stride) {
  rest_stride_ = stride;
  m_rest_.assign(m_.size() * stride, 0.0);
  v_rest_.assign(m_.size() * stride, 0.0);
}

void GaussianAdam::Resize(size_t n) {
  m_.resize(n, GaussianGrad{});
  v_.resize(n, GaussianGrad{});
  m_rest_.resize(n * rest_stride_, 0.0);
  v_rest_.resize(n * rest_stride_, 0.0);
  steps_.resize(n, 0);
}

void GaussianAdam::Keep(const std::vector<bool>& keep) {
  size_t j = 0;
  for (size_t i = 0; i < m_.size(); ++i) {
    if (!keep[i]) continue;
    m_[j] = m_[i];
    v_[j] = v_[i];
    for (size_t k = 0; k < rest_stride_; ++k) {
      m_rest_[j * rest_stride_ + k] = m_rest_[i * rest_stride_ + k];
      v_rest_[j * rest_stride_ + k] = v_rest_[i * rest_stride_ + k];
    }
    steps_[j] = steps_[i];
    ++j;
  }
  Resize(j);
  m_.resize(j);
  v_.resize(j);
  m_rest_.resize(j * rest_stride_);
  v_rest_.resize(j * rest_stride_);
  steps_.resize(j);
}

void GaussianAdam::Append(size_t /*source*/) { Resize(m_.size() + 1); }

void VectorAdam::Step(const std::vector<size_t>& active, const std::vector<double>& grad, double lr,
                      std::vector<double>* x) {
  for (size_t i : active) {
    const int t = ++steps_[i];
    m_[i] = o_.beta1 * m_[i] + (1 - o_.beta1) * grad[i];
    v_[i] = o_.beta2 * v_[i] + (1 - o_.beta2) * grad[i] * grad[i];
    const double mh = m_[i] / (1.0 - std::pow(o_.beta1, t)), vh = v_[i] / (1.0 - std::pow(o_.beta2, t));
    (*x)[i] -= lr * mh / (std::sqrt(vh) + o_.epsilon);
  }
}

void VectorAdam::Resize(size_t n) {
  m_.resize(n, 0.0);
  v_.resize(n, 0.0);
  steps_.resize(n, 0);
}

}  // namespace dkvins::map
