#include "backend/feature_manager.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace dkvins::backend {

int FeatureManager::AddFrame(int frame, const FeatureFrame& ff) {
  int tracked = 0;
  for (const auto& f : ff.features) {
    if (!f.xy0.allFinite() || (f.has_right && !f.xy1.allFinite())) continue;
    FeatureObservation o{frame, f.xy0, f.has_right, f.xy1, f.vel0, f.vel1, f.uv0.y(), f.uv1.y()};
    auto it = tracks_.find(f.id);
    if (it == tracks_.end()) {
      FeatureTrack t;
      t.id = f.id;
      t.obs.push_back(o);
      tracks_.emplace(f.id, std::move(t));
    } else {
      if (it->second.obs.back().frame >= frame) continue;  // duplicate id in one frame
      it->second.obs.push_back(o);
      ++tracked;
    }
  }
  return tracked;
}

namespace {
std::vector<double> Parallaxes(const std::map<FeatureId, FeatureTrack>& tracks, int a, int b) {
  std::vector<double> out;
  for (const auto& [id, t] : tracks) {
    const FeatureObservation *oa = nullptr, *ob = nullptr;
    for (const auto& o : t.obs) {
      if (o.frame == a) oa = &o;
      if (o.frame == b) ob = &o;
    }
    if (oa && ob) out.push_back((oa->xy0 - ob->xy0).norm());
  }
  return out;
}
}  // namespace

double FeatureManager::MedianParallax(int a, int b, int* count) const {
  std::vector<double> p = Parallaxes(tracks_, a, b);
  if (count) *count = static_cast<int>(p.size());
  if (p.empty()) return 0.0;
  std::nth_element(p.begin(), p.begin() + p.size() / 2, p.end());
  return p[p.size() / 2];
}

double FeatureManager::MeanParallax(int a, int b, int* count) const {
  return MeanParallax(a, b, Mat3::Identity(), count);
}

double FeatureManager::MeanParallax(int a, int b, const Mat3& R_Cb_Ca, int* count) const {
  const bool rotate = !R_Cb_Ca.isIdentity(0.0);
  double sum = 0.0;
  int n = 0;
  for (const auto& [id, t] : tracks_) {
    const FeatureObservation *oa = nullptr, *ob = nullptr;
    for (const auto& o : t.obs) {
      if (o.frame == a) oa = &o;
      if (o.frame == b) ob = &o;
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
      poses.push_back(cams.T_W_C0[o.frame]);
      xys.push_back(o.xy0);
      if (o.has_right) {
        poses.push_back(cams.T_W_C1[o.frame]);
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
  return cams.T_W_C0[t.anchor()] * p_C;
}

void FeatureManager::RemoveFrame(int frame, const CameraPoses& cams_before) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    FeatureTrack& t = it->second;
    const bool anchor_removed = t.anchor() == frame;
    Vec3 p_W = Vec3::Zero();
    if (anchor_removed && t.HasDepth()) p_W = PointInWorld(t, cams_before);
    std::vector<FeatureObservation> kept;
    int new_anchor_old_index = -1;
    for (auto o : t.obs) {
      if (o.frame == frame) continue;
      if (new_anchor_old_index < 0) new_anchor_old_index = o.frame;
      if (o.frame > frame) --o.frame;
      kept.push_back(o);
    }
    if (kept.empty()) {
      it = tracks_.erase(it);
      continue;
    }
    t.obs = std::move(kept);
    if (anchor_removed && t.HasDepth()) {
      const double z = (cams_before.T_W_C0[new_anchor_old_index].Inverse() * p_W).z();
      t.inv_depth = z > 0.05 ? 1.0 / z : -1.0;
    }
    ++it;
  }
}

}  // namespace dkvins::backend
