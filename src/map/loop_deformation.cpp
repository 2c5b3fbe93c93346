#include "map/loop_deformation.h"

#include "core/error.h"
#include "map/rasterizer.h"

namespace dkvins::map {

namespace {

std::vector<SE3> Corrections(const std::vector<SE3>& old_poses, const std::vector<SE3>& new_poses) {
  if (old_poses.size() != new_poses.size())
    throw Error("map loop deformation: " + std::to_string(old_poses.size()) + " old keyframe poses but " +
                std::to_string(new_poses.size()) + " new ones");
  std::vector<SE3> delta(old_poses.size());
  for (size_t k = 0; k < old_poses.size(); ++k) delta[k] = new_poses[k] * old_poses[k].Inverse();
  return delta;
}

// A rigid move of a splat turns its view-dependent colour with it (spherical_harmonics.h).
void Move(const SE3& D, const GaussianSet& set, Gaussian* g) {
  g->set_mean(D * g->mean());
  g->set_rotation(D.so3() * g->rotation());
  if (set.sh_degree > 0) RotateSh(set.sh_degree, set.channels, D.R(), &g->sh_rest);
}

}  // namespace

size_t DeformWithKeyframes(const std::vector<SE3>& old_poses, const std::vector<SE3>& new_poses, GaussianSet* set) {
  const std::vector<SE3> delta = Corrections(old_poses, new_poses);
  size_t moved = 0;
  for (Gaussian& g : set->gaussians) {
    if (g.seed_keyframe < 0 || g.seed_keyframe >= static_cast<int>(delta.size())) continue;
    Move(delta[g.seed_keyframe], *set, &g);
    ++moved;
  }
  return moved;
}

Contributions ContributionWeights(const GaussianSet& set, const std::vector<View>& views, const RasterOptions& o) {
  Contributions out(views.size());
  // The weights are the colour gradient of a degree-0 render (with SH a clamped colour passes
  // none): the set without its higher bands.
  GaussianSet flat;
  if (set.sh_degree > 0) {
    flat.channels = set.channels;
    flat.gaussians = set.gaussians;
    for (Gaussian& g : flat.gaussians) g.sh_rest.clear();
  }
  const GaussianSet& use = set.sh_degree > 0 ? flat : set;
  for (size_t k = 0; k < views.size(); ++k) {
    const RenderResult r = Render(use, views[k], o);
    Image ones = r.image;
    for (double& v : ones.data) v = 0;
    for (size_t p = 0; p < ones.data.size(); p += ones.channels) ones.data[p] = 1;  // channel 0
    const RenderGradients g = RenderBackward(use, views[k], o, r, ones);
    for (size_t i = 0; i < g.params.size(); ++i)
      if (g.visible[i] && g.params[i][kColour] > 0) out[k].push_back({static_cast<int>(i), float(g.params[i][kColour])});
  }
  return out;
}

ObserverDeformation DeformWithObservers(const std::vector<SE3>& old_poses, const std::vector<SE3>& new_poses,
                                        const Contributions& contributions, GaussianSet* set, int rounds) {
  if (rounds < 1) throw Error("map loop deformation: rounds must be >= 1");
  const std::vector<SE3> delta = Corrections(old_poses, new_poses);
  if (contributions.size() != delta.size())
    throw Error("map loop deformation: " + std::to_string(contributions.size()) + " contribution lists for " +
                std::to_string(delta.size()) + " keyframes");
  const size_t n = set->size();
  std::vector<Vec6> xi(n, Vec6::Zero());  // per Gaussian: sum_k w_ik Log(D_k), then the blend
  std::vector<double> weight(n, 0.0);
  for (size_t k = 0; k < delta.size(); ++k) {
    const Vec6 log_k = delta[k].Log();
    for (const auto& [i, w] : contributions[k]) {
      if (i < 0 || static_cast<size_t>(i) >= n) throw Error("map loop deformation: contribution index out of range");
      xi[i] += double(w) * log_k;
      weight[i] += w;
    }
  }
  std::vector<bool> blended(n, false);
  for (size_t i = 0; i < n; ++i) {
    const Gaussian& g = set->gaussians[i];
    if (weight[i] > 0) {
      xi[i] /= weight[i];
      blended[i] = true;
    } else if (g.seed_keyframe >= 0 && g.seed_keyframe < static_cast<int>(delta.size())) {
      xi[i] = delta[g.seed_keyframe].Log();
    }
  }
  // Each keyframe's correction: the blend of what it sees; further rounds smooth both in turn.
  std::vector<Vec6> xk(delta.size());
  for (int round = 0; round < rounds; ++round) {
    for (size_t k = 0; k < delta.size(); ++k) {
      Vec6 sum = Vec6::Zero();
      double w_sum = 0;
      for (const auto& [i, w] : contributions[k]) {
        sum += double(w) * xi[i];
        w_sum += w;
      }
      xk[k] = w_sum > 0 ? Vec6(sum / w_sum) : delta[k].Log();
    }
    if (round + 1 == rounds) break;
    std::vector<Vec6> next(n, Vec6::Zero());
    for (size_t k = 0; k < delta.size(); ++k)
      for (const auto& [i, w] : contributions[k]) next[i] += double(w) * xk[k];
    for (size_t i = 0; i < n; ++i)
      if (blended[i]) xi[i] = next[i] / weight[i];
  }
  ObserverDeformation res;
  for (size_t i = 0; i < n; ++i) {
    Gaussian& g = set->gaussians[i];
    if (!blended[i] && !(g.seed_keyframe >= 0 && g.seed_keyframe < static_cast<int>(delta.size()))) continue;
    Move(SE3::Exp(xi[i]), *set, &g);
    ++res.moved;
  }
  for (size_t k = 0; k < delta.size(); ++k) res.keyframe_poses.push_back(SE3::Exp(xk[k]) * old_poses[k]);
  return res;
}

}  // namespace dkvins::map
