#include "backend/feature_manager.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace dkvins::backend {

void CameraPoses::Add(FrameKey key, const SE3& T_W_C0_k, const SE3& T_W_C1_k) {
  if (!keys.empty() && key <= keys.back())
    throw Error(fmt::format("CameraPoses: key {} after key {} (keys must increase)", key, keys.back()));
  keys.push_back(key);
  T_W_C0.push_back(T_W_C0_k);
  T_W_C1.push_back(T_W_C1_k);
}

size_t CameraPoses::Index(FrameKey key) const {
  const auto it = std::lower_bound(keys.begin(), keys.end(), key);
  if (it == keys.end() || *it != key) throw Error(fmt::format("CameraPoses: no window frame has key {}", key));
  return static_cast<size_t>(it - keys.begin());
}

int FeatureManager::AddFrame(FrameKey key, const FeatureFrame& ff) {
  int tracked = 0;
  for (const auto& f : ff.features) {
    if (!f.xy0.allFinite() || (f.has_right && !f.xy1.allFinite())) continue;
    FeatureObservation o{key, f.xy0, f.has_right, f.xy1, f.vel0, f.vel1, f.uv0.y(), f.uv1.y()};
    auto it = tracks_.find(f.id);
    if (it == tracks_.end()) {
      FeatureTrack t;
      t.id = f.id;
      t.obs.push_back(o);
      tracks_.emplace(f.id, std::move(t));
    } else {
      if (it->second.obs.back().key >= key) continue;  // duplicate id in one frame
      it->second.obs.push_back(o);
      ++tracked;
    }
  }
  return tracked;
}

namespace {
std::vector<double> Parallaxes(const std::map<FeatureId, FeatureTrack>& tracks, FrameKey a, FrameKey b) {
  std::vector<double> out;
  for (const auto& [id, t] : tracks) {
    const FeatureObservation *oa = nullptr, *ob = nullptr;
    for (const auto& o : t.obs) {
      if (o.key == a) oa = &o;
      if (o.key == b) ob = &o;
    }
    if (oa && ob) out.push_back((oa->xy0 - ob->xy0).norm());
  }
  return out;
}
}  // namespace

double FeatureManager::MedianParallax(FrameKey a, FrameKey b, int* count) const {
  std::vector<double> p = Parallaxes(tracks_, a, b);
  if (count) *count = static_cast<int>(p.size());
  if (p.empty()) return 0.0;
  std::nth_element(p.begin(), p.begin() + p.size() / 2, p.end());
  return p[p.size() / 2];
}

double FeatureManager::MeanParallax(FrameKey a, FrameKey b, int* count) const {
  return MeanParallax(a, b, Mat3::Identity(), count);
}

double FeatureManager::MeanParallax(FrameKey a, FrameKey b, const Mat3& R_Cb_Ca, int* count) const {
  const bool rotate = !R_Cb_Ca.isIdentity(0.0);
  double sum = 0.0;
  int n = 0;
  for (const auto& [id, t] : tracks_) {
    const FeatureObservation *oa = nullptr, *ob = nullptr;
    for (const auto& o : t.obs) {
      if (o.key == a) oa = &o;
      if (o.key == b) ob = &o;
    }
    if (!oa || !ob) continue;
    Vec2 xa = oa->xy0;
    if (rotate) {
      const Vec3 ray = R_Cb_Ca * Vec3(xa.x(), xa.y(), 1.0);
      if (ray.z() <= 1e-6) continue;
      xa = ray.head<2>() / ray.z();
    }
    sum += (xa - ob->xy0).norm();
    ++n;
  }
  if (count) *count = n;
  return n ? sum / n : 0.0;
}

namespace {
// Linear (DLT) triangulation from normalized observations and camera poses.
bool TriangulateRays(const std::vector<SE3>& T_W_C, const std::vector<Vec2>& xy, Vec3* p_W) {
  Eigen::MatrixXd A(2 * xy.size(), 4);
  for (size_t k = 0; k < xy.size(); ++k) {
    const SE3 T_C_W = T_W_C[k].Inverse();
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = T_C_W.R();
    P.col(3) = T_C_W.t();
    A.row(2 * k) = xy[k].x() * P.row(2) - P.row(0);
    A.row(2 * k + 1) = xy[k].y() * P.row(2) - P.row(1);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h(3)) < 1e-12) return false;
  *p_W = h.head<3>() / h(3);
  return p_W->allFinite();
}
}  // namespace

int FeatureManager::Triangulate(const CameraPoses& cams, double min_angle_rad, double min_depth,
                                double max_depth) {
  int made = 0;
  const double cos_min = std::cos(min_angle_rad);
  for (auto& [id, t] : tracks_) {
    if (t.HasDepth()) continue;
    std::vector<SE3> poses;
    std::vector<Vec2> xys;
    for (const auto& o : t.obs) {
      const size_t i = cams.Index(o.key);
      poses.push_back(cams.T_W_C0[i]);
      xys.push_back(o.xy0);
      if (o.has_right) {
        poses.push_back(cams.T_W_C1[i]);
        xys.push_back(o.xy1);
      }
    }
    if (xys.size() < 2) continue;
    // Largest ray angle among observations, against the anchor ray.
    const Vec3 ray0 = (poses[0].R() * xys[0].homogeneous()).normalized();
    double best_cos = 1.0;
    for (size_t k = 1; k < xys.size(); ++k)
      best_cos = std::min(best_cos, ray0.dot((poses[k].R() * xys[k].homogeneous()).normalized()));
    if (best_cos > cos_min) continue;
    Vec3 p_W;
    if (!TriangulateRays(poses, xys, &p_W)) continue;
    bool ok = true;
    for (const auto& T : poses) {
      const double z = (T.Inverse() * p_W).z();
      if (!(z > min_depth && z < max_depth)) ok = false;
    }
    if (!ok) continue;
    t.inv_depth = 1.0 / (poses[0].Inverse() * p_W).z();
    ++made;
  }
  return made;
}

Vec3 FeatureManager::PointInWorld(const FeatureTrack& t, const CameraPoses& cams) {
  const Vec3 p_C = t.obs.front().xy0.homogeneous() / t.inv_depth;
  return cams.C0(t.anchor_key()) * p_C;
}

void FeatureManager::RemoveFrame(FrameKey key, const CameraPoses& cams_before) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    FeatureTrack& t = it->second;
    const bool anchor_removed = t.anchor_key() == key;
    Vec3 p_W = Vec3::Zero();
    if (anchor_removed && t.HasDepth()) p_W = PointInWorld(t, cams_before);
    t.obs.erase(std::remove_if(t.obs.begin(), t.obs.end(), [key](const FeatureObservation& o) { return o.key == key; }),
                t.obs.end());
    if (t.obs.empty()) {
      it = tracks_.erase(it);
      continue;
    }
    if (anchor_removed && t.HasDepth()) {
      const double z = (cams_before.C0(t.anchor_key()).Inverse() * p_W).z();
      t.inv_depth = z > 0.05 ? 1.0 / z : -1.0;
    }
    ++it;
  }
}

}  // namespace dkvins::backend
