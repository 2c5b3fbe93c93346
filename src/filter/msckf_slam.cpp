// Msckf: SLAM features (msckf.max_slam_features; slam_feature.h for the representation). A track
// that spans the window joins the state by delayed initialization (triangulated over the clones,
// its null-space part used as an MSCKF feature, the remaining 3 rows giving the feature's estimate
// and covariance); each later observation is an EKF measurement, chi-square gated; a feature that
// is lost, fails the gate or leaves the depth range is removed (with its rows and columns of P).
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "core/log.h"
#include "filter/ekf_update.h"
#include "filter/msckf.h"

namespace dkvins::filter {

bool Msckf::IsSlamFeature(FeatureId id) const {
  for (const SlamFeature& f : s_.slam)
    if (f.id == id) return true;
  return false;
}

void Msckf::RemoveLostSlamFeatures(const FeatureFrame& frame) {
  if (s_.slam.empty()) return;
  std::unordered_map<FeatureId, bool> in_frame;
  for (const auto& f : frame.features) in_frame[f.id] = true;
  for (int j = static_cast<int>(s_.slam.size()) - 1; j >= 0; --j)
    if (!in_frame.count(s_.slam[static_cast<size_t>(j)].id)) s_.RemoveSlamFeature(j);
}

void Msckf::LinearizeSlamObservations(const FeatureFrame& frame, UpdateRows* u) {
  if (s_.slam.empty()) return;
  std::unordered_map<FeatureId, const TrackedFeature*> seen;
  for (const auto& f : frame.features) seen[f.id] = &f;
  const int newest = static_cast<int>(s_.clones.size()) - 1;
  const double sigma = msckf_.pixel_sigma / options_.focal_px;
  for (size_t j = 0; j < s_.slam.size(); ++j) {
    const SlamFeature& sf = s_.slam[j];
    const auto it = seen.find(sf.id);
    if (it == seen.end()) continue;  // RemoveLostSlamFeatures ran first
    const TrackedFeature& tf = *it->second;
    std::vector<FeatureObservation> obs{{newest, 0, tf.xy0, cameras_[0].RowTimeOffsetS(tf.uv0.y())}};
    if (stereo_ && tf.has_right) obs.push_back({newest, 1, tf.xy1, cameras_[1].RowTimeOffsetS(tf.uv1.y())});
    FeatureLinearization lin;
    if (!LinearizeSlamFeature(s_, sf, obs, msckf_.first_estimate_jacobians, &lin)) {
      u->slam_rejected.push_back(sf.id);
      continue;
    }
    WhitenByLens(obs, &lin);
    lin.H_x.middleCols<kSlamDim>(s_.SlamIndex(static_cast<int>(j))) += lin.H_f;
    HoldExtrinsicTranslations(&lin);
    const int dof = static_cast<int>(lin.r.size());
    const double d2 = MahalanobisDistanceSparse(lin.H_x, lin.r, s_.P, sigma * sigma);
    if (d2 > Chi2Threshold(dof)) {
      spdlog::trace("msckf: SLAM feature {} gated: {:.1f} > {:.1f}", sf.id, d2, Chi2Threshold(dof));
      u->slam_rejected.push_back(sf.id);
      continue;
    }
    u->slam_rows += dof;
    u->slam_obs.push_back(std::move(lin));
  }
}

bool Msckf::LinearizeSlamInit(const Candidate& c, const GateCovariance& gate, UpdateRows* u) {
  const Triangulation tri = TriangulateCandidate(c);
  if (!tri.ok) return false;
  // Anchored in camera 0 of the newest clone: the one that stays longest in the window.
  SlamFeature f;
  f.id = c.id;
  f.anchor = static_cast<int>(s_.clones.size()) - 1;
  const Clone& a = s_.clones.back();
  const Vec3 p_C = (a.T_W_B * s_.T_B_C[0]).Inverse() * tri.p_W;
  const Vec3 p_C_fej = (a.T_W_B_fej * s_.T_B_C[0]).Inverse() * tri.p_W;  // the same point from the first estimate
  if (!(p_C.z() > options_.min_depth_m) || !(p_C_fej.z() > options_.min_depth_m)) return false;
  f.abr = InverseDepthOf(p_C);
  f.abr_fej = InverseDepthOf(p_C_fej);
  FeatureLinearization lin;
  if (!LinearizeSlamFeature(s_, f, c.obs, msckf_.first_estimate_jacobians, &lin)) return false;
  WhitenByLens(c.obs, &lin);
  HoldExtrinsicTranslations(&lin);
  SlamInit init;
  init.f = f;
  ProjectOutFeature(&lin, &init.seen);
  // The 3 rows must fix the point: H_f1 well conditioned.
  const Eigen::JacobiSVD<Mat3> svd{Mat3(init.seen.H_f)};
  const Vec3 sv = svd.singularValues();
  if (!(sv(2) > 1e-6 * sv(0))) return false;
  if (!PassesGate(lin, gate, c.id)) return false;
  u->rows += static_cast<int>(lin.r.size());
  u->accepted.push_back(std::move(lin));
  u->inits.push_back(std::move(init));
  points_[c.id] = tri.p_W;
  return true;
}

void Msckf::AddSlamFeatures(const std::vector<SlamInit>& inits, const VecX& dx) {
  if (inits.empty()) return;
  const int k = static_cast<int>(inits.size()), n = s_.dim();
  const double sigma2 = std::pow(msckf_.pixel_sigma / options_.focal_px, 2);
  // df = H_f1^-1 (r1 - H_x1 dx_true - n1), dx_true = dx + e with e ~ N(0, P+):
  // estimate f + H_f1^-1 (r1 - H_x1 dx), error G e - H_f1^-1 n1 with G = -H_f1^-1 H_x1.
  MatX G(kSlamDim * k, n);
  MatX C = MatX::Zero(kSlamDim * k, kSlamDim * k);
  std::vector<SlamFeature> features;
  for (int i = 0; i < k; ++i) {
    const SlamInit& in = inits[static_cast<size_t>(i)];
    const Mat3 Hinv = Mat3(in.seen.H_f).inverse();
    G.middleRows(kSlamDim * i, kSlamDim) = -Hinv * in.seen.H_x;
    C.block<3, 3>(kSlamDim * i, kSlamDim * i) = sigma2 * Hinv * Hinv.transpose();
    SlamFeature f = in.f;
    f.abr += Hinv * (in.seen.r - in.seen.H_x * dx);
    features.push_back(f);
  }
  const MatX GP = G * s_.P;
  s_.AddSlamFeatures(features, GP, GP * G.transpose() + C);
  slam_initialized_ += k;
}

void Msckf::RemoveSlamFeatures(const std::vector<FeatureId>& ids) {
  const double rho_min = 1.0 / options_.max_depth_m, rho_max = 1.0 / options_.min_depth_m;
  for (int j = static_cast<int>(s_.slam.size()) - 1; j >= 0; --j) {
    const SlamFeature& f = s_.slam[static_cast<size_t>(j)];
    const bool depth_ok = std::isfinite(f.abr.z()) && f.abr.z() > rho_min && f.abr.z() < rho_max;
    if (!depth_ok || std::find(ids.begin(), ids.end(), f.id) != ids.end()) s_.RemoveSlamFeature(j);
  }
}

void Msckf::ReanchorSlamFeatures() {
  const int newest = static_cast<int>(s_.clones.size()) - 1;
  for (int j = static_cast<int>(s_.slam.size()) - 1; j >= 0; --j) {
    if (s_.slam[static_cast<size_t>(j)].anchor != 0) continue;
    if (!ChangeAnchor(&s_, j, newest, msckf_.first_estimate_jacobians, Cam0TranslationHeld()))
      s_.RemoveSlamFeature(j);
  }
}

void Msckf::RecordSlamPoints() {
  for (const SlamFeature& f : s_.slam)
    points_[f.id] = SlamFeatureWorld(s_.clones[static_cast<size_t>(f.anchor)].T_W_B, s_.T_B_C[0], f.abr);
}

}  // namespace dkvins::filter
