// Msckf measurements: feature tracks, the MSCKF feature update and the zero-velocity update.
#include <algorithm>
#include <cmath>

#include "core/log.h"
#include "filter/ekf_update.h"
#include "filter/msckf.h"

namespace dkvins::filter {

void Msckf::AddObservations(const FeatureFrame& frame) {
  for (const auto& f : frame.features) {
    if (IsSlamFeature(f.id)) continue;  // in the state: updated by LinearizeSlamObservations
    TrackObservation o;
    o.t = s_.clones.back().t;  // the frame's clone
    o.xy0 = f.xy0;
    o.has_right = stereo_ && f.has_right;
    o.xy1 = f.xy1;
    o.dt_row0 = cameras_[0].RowTimeOffsetS(f.uv0.y());
    if (o.has_right) o.dt_row1 = cameras_[1].RowTimeOffsetS(f.uv1.y());
    tracks_[f.id].push_back(o);
  }
}

std::vector<FeatureObservation> Msckf::ToObservations(const Track& track, const std::map<Timestamp, int>& clone_of) const {
  std::vector<FeatureObservation> out;
  for (const auto& o : track) {
    const auto it = clone_of.find(o.t);
    if (it == clone_of.end()) continue;
    out.push_back({it->second, 0, o.xy0, o.dt_row0});
    if (o.has_right) out.push_back({it->second, 1, o.xy1, o.dt_row1});
  }
  return out;
}

// Features whose track ended in this frame, or that were seen by the clone about to be
// marginalized, longest first. Lost tracks are closed here; tracks in the oldest clone stay open
// until the update decides (MarginalizeOldestClones drops their oldest observation).
std::vector<Msckf::Candidate> Msckf::SelectFeatures(const FeatureFrame& frame, const std::map<Timestamp, int>& clone_of) {
  std::unordered_map<FeatureId, bool> in_frame;
  for (const auto& f : frame.features) in_frame[f.id] = true;
  const bool window_full = static_cast<int>(s_.clones.size()) > msckf_.max_clones;
  const Timestamp oldest = s_.clones.front().t;
  std::vector<Candidate> out;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    const bool lost = !in_frame.count(it->first);
    const bool in_oldest = window_full && !it->second.empty() && it->second.front().t == oldest;
    if (lost || in_oldest) {
      auto obs = ToObservations(it->second, clone_of);
      if (static_cast<int>(obs.size()) >= msckf_.min_observations) out.push_back({it->first, std::move(obs), lost});
    }
    it = lost ? tracks_.erase(it) : std::next(it);
  }
  std::stable_sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) { return a.obs.size() > b.obs.size(); });
  if (static_cast<int>(out.size()) > msckf_.max_features_per_update) out.resize(msckf_.max_features_per_update);
  return out;
}

Triangulation Msckf::TriangulateCandidate(const Candidate& c) const {
  TriangulationOptions to;
  to.min_depth_m = options_.min_depth_m;
  to.max_depth_m = options_.max_depth_m;
  to.min_angle_deg = msckf_.min_triangulation_angle_deg;
  to.max_rms = msckf_.max_triangulation_rms_px / options_.focal_px;
  std::vector<SE3> T_W_C;
  std::vector<Vec2> xy;
  for (const auto& o : c.obs) {
    const Clone& clone = s_.clones[o.clone];
    T_W_C.push_back(clone.PoseAfter(clone.T_W_B, o.dt_row) * s_.T_B_C[static_cast<size_t>(o.cam)]);
    xy.push_back(o.xy);
  }
  const Triangulation tri = TriangulateFeature(T_W_C, xy, to);
  if (!tri.ok) spdlog::trace("msckf: feature {} ({} rays) not triangulated: {}", c.id, c.obs.size(), tri.why);
  return tri;
}

void Msckf::HoldExtrinsicTranslations(FeatureLinearization* f) const {
  if (extrinsic_translations_free_ || s_.extrinsics_in_state == 0) return;
  // Mono: cam0's translation. Stereo: only the rig's translation is unobservable (along the
  // rotation axis); the baseline is seen by every stereo match and, held, a wrong one breaks the
  // stereo geometry (cam0 3 cm off on `easy`: the rotations drift to 11 deg, the filter diverges).
  // So cam1 holds the rig and cam0 is estimated against it.
  f->H_x.middleCols<3>(s_.ExtrinsicIndex(s_.extrinsics_in_state - 1) + 3).setZero();
}

bool Msckf::Cam0TranslationHeld() const { return !extrinsic_translations_free_ && s_.extrinsics_in_state == 1; }

Mat2 Msckf::LensWhitening(int cam, const Vec2& xy) const {
  if (whitening_.PerObservation(cam)) return (msckf_.pixel_sigma / options_.focal_px) * whitening_.At(cam, xy);
  Vec2 uv;
  Mat2 J;
  if (!msckf_.whiten_pinhole_by_lens || !options_.whiten_by_lens ||
      !cameras_[static_cast<size_t>(cam)].camera.DistortFromNormalized(xy, &uv, &J) || !J.allFinite() ||
      !(std::abs(J.determinant()) > 0.0))
    return Mat2::Identity();
  return J / options_.focal_px;
}

void Msckf::WhitenByLens(const std::vector<FeatureObservation>& obs, FeatureLinearization* f) const {
  const bool any = msckf_.whiten_pinhole_by_lens && options_.whiten_by_lens;
  for (size_t k = 0; k < obs.size(); ++k) {
    if (!any && !whitening_.PerObservation(obs[k].cam)) continue;
    const Mat2 S = LensWhitening(obs[k].cam, obs[k].xy);
    const auto rows = static_cast<Eigen::Index>(2 * k);
    f->H_x.middleRows<2>(rows) = S * f->H_x.middleRows<2>(rows);
    f->H_f.middleRows<2>(rows) = S * f->H_f.middleRows<2>(rows);
    f->r.segment<2>(rows) = S * f->r.segment<2>(rows);
  }
}

bool Msckf::PassesGate(const FeatureLinearization& f, const GateCovariance& gate, FeatureId id) {
  const int dof = static_cast<int>(f.r.size());
  if (dof < 1) return false;
  // Feature rows are zero on the IMU block and the SLAM features: gated with the rest only.
  const double sigma = msckf_.pixel_sigma / options_.focal_px;
  const MatX H = f.H_x(Eigen::all, gate.cols);
  const double d2 = gate.llt.info() == Eigen::Success ? MahalanobisDistance(H, f.r, gate.llt.matrixL(), sigma * sigma)
                                                      : MahalanobisDistance(H, f.r, gate.P, sigma * sigma);
  return GateAccepts(d2, dof, id);
}

bool Msckf::PassesGate(const SparseFeatureRows& f, FeatureId id) {
  const int dof = static_cast<int>(f.r.size()) - 3;
  if (dof < 1) return false;
  const double sigma = msckf_.pixel_sigma / options_.focal_px;
  return GateAccepts(NullSpaceMahalanobis(f, s_.P, sigma * sigma), dof, id);
}

bool Msckf::GateAccepts(double d2, int dof, FeatureId id) {
  ++gate_stats_.tested;
  gate_stats_.sum_d2 += d2;
  gate_stats_.sum_dof += dof;
  if (d2 <= Chi2Threshold(dof)) return true;
  ++gate_stats_.rejected;
  spdlog::trace("msckf: feature {} gated: {:.1f} > {:.1f} ({} dof)", id, d2, Chi2Threshold(dof), dof);
  return false;
}

// Triangulates, linearizes and gates one feature (its point projected out:
// null_space_information.h). False: not usable (*low_parallax: only because the rays are still
// too parallel).
bool Msckf::LinearizeCandidate(const Candidate& c, SparseFeatureRows* f, bool* low_parallax) {
  const Triangulation tri = TriangulateCandidate(c);
  *low_parallax = tri.low_parallax;
  if (!tri.ok) return false;
  FeatureLinearization lin;
  if (!LinearizeFeature(s_, c.obs, tri.p_W, msckf_.first_estimate_jacobians, &lin)) return false;
  WhitenByLens(c.obs, &lin);
  HoldExtrinsicTranslations(&lin);
  *f = MakeSparseFeatureRows(lin);
  if (!PassesGate(*f, c.id)) return false;
  points_[c.id] = tri.p_W;
  return true;
}

void Msckf::AddMsckfFeature(const SparseFeatureRows& f, UpdateRows* u) const {
  AddNullSpaceInformation(f, u->index_of, &u->A, &u->b);
  u->rows += static_cast<int>(f.r.size()) - 3;
  ++u->features;
}

void Msckf::UpdateWithFeatures(const FeatureFrame& frame) {
  RemoveLostSlamFeatures(frame);
  std::map<Timestamp, int> clone_of;
  for (size_t i = 0; i < s_.clones.size(); ++i) clone_of[s_.clones[i].t] = static_cast<int>(i);
  const std::vector<Candidate> candidates = SelectFeatures(frame, clone_of);
  extrinsic_translations_free_ = s_.extrinsics_in_state > 0 && ExtrinsicTranslationsExcited();
  int low_parallax = 0, room = msckf_.max_slam_features - static_cast<int>(s_.slam.size());
  GateCovariance gate;  // for the SLAM initializations' projected rows
  gate.cols = CalibrationAndCloneColumns();
  if (room > 0) {
    gate.P = s_.P(gate.cols, gate.cols);
    gate.llt.compute(gate.P);
  }
  UpdateRows u;
  u.index_of.assign(static_cast<size_t>(s_.dim()), -1);
  for (size_t k = 0; k < gate.cols.size(); ++k) u.index_of[static_cast<size_t>(gate.cols[k])] = static_cast<int>(k);
  u.A = MatX::Zero(gate.cols.size(), gate.cols.size());
  u.b = VecX::Zero(gate.cols.size());
  LinearizeSlamObservations(frame, &u);
  const bool per_camera = StereoGeometryUncertain();
  for (const Candidate& c : candidates) {
    // A track that spans the window (still seen, in the oldest clone) joins the state if there is room.
    if (!c.lost && room > 0 && LinearizeSlamInit(c, gate, &u)) {
      --room;
      tracks_.erase(c.id);
      continue;
    }
    SparseFeatureRows f;
    bool parallel = false;
    const bool stereo_track = std::any_of(c.obs.begin(), c.obs.end(), [](const FeatureObservation& o) { return o.cam == 1; });
    if (per_camera && stereo_track) {
      const bool used = AddPerCameraFeatures(c, &u);
      if (!c.lost && used) tracks_.erase(c.id);
      continue;
    }
    const bool ok = LinearizeCandidate(c, &f, &parallel);
    low_parallax += parallel;
    // A track still seen keeps waiting for parallax; otherwise its measurements are spent.
    if (!c.lost && (ok || !parallel)) tracks_.erase(c.id);
    if (ok) {
      AddMsckfFeature(f, &u);
    } else if (!parallel && stereo_track && s_.extrinsics_in_state == 2) {
      AddPerCameraFeatures(c, &u);
    }
  }
  spdlog::debug("msckf: t={} {} features: {} rows, {} low parallax; {} SLAM features ({} rows, +{} -{})", frame.t,
                candidates.size(), u.rows, low_parallax, s_.slam.size(), u.slam_rows, u.inits.size(), u.slam_rejected.size());
  ApplyUpdate(&u);
}

// While both extrinsics are estimated, the stereo geometry may be wrong (cam0 2 deg off: 16 px
// across the baseline). A stereo track then fails the triangulation or the gate, or, accepted,
// pulls the rotations along the direction the stereo rows cannot tell from the baseline and the
// depths (about the camera's y axis: a horizontal shift is a disparity), although each camera's
// own track is consistent. So for a stereo track that fails (and, with
// msckf.per_camera_extrinsic_sigma_rad, for every one while the rotations are uncertain), its
// cameras' tracks are used as two features (each with its own point projected out: no
// measurement used twice, only the stereo link is lost); with the IMU they fix each camera's
// rotation (the motion seen in each camera against the body's) until the stereo tracks agree.
bool Msckf::StereoGeometryUncertain() const {
  if (s_.extrinsics_in_state < 2 || msckf_.per_camera_extrinsic_sigma_rad <= 0) return false;
  double var = 0;
  for (int cam = 0; cam < 2; ++cam) {
    const int e = s_.ExtrinsicIndex(cam);
    var = std::max(var, s_.P.block<3, 3>(e, e).diagonal().maxCoeff());
  }
  return std::sqrt(var) > msckf_.per_camera_extrinsic_sigma_rad;
}

// False: neither camera's track was spent (each still too parallel, or too short).
bool Msckf::AddPerCameraFeatures(const Candidate& c, UpdateRows* u) {
  bool used = false;
  for (int cam = 0; cam < 2; ++cam) {
    Candidate one{c.id, {}, c.lost};
    for (const auto& o : c.obs)
      if (o.cam == cam) one.obs.push_back(o);
    if (one.obs.size() == c.obs.size() || static_cast<int>(one.obs.size()) < msckf_.min_observations) continue;
    SparseFeatureRows f;
    bool parallel = false;
    if (!LinearizeCandidate(one, &f, &parallel)) {
      used = used || !parallel;
      continue;
    }
    used = true;
    AddMsckfFeature(f, u);
  }
  return used;
}

std::vector<int> Msckf::CalibrationAndCloneColumns() const {
  std::vector<int> cols;
  for (int c = kImuDim; c < s_.SlamIndex(0); ++c) cols.push_back(c);
  for (int c = s_.CloneIndex(0); c < s_.dim(); ++c) cols.push_back(c);
  return cols;
}

// Compresses the MSCKF rows over the calibration and clone columns (the others are zero there)
// from their normal equations, appends the SLAM features' rows and applies all; then the new
// SLAM features join and the rejected ones leave.
void Msckf::ApplyUpdate(UpdateRows* u) {
  if (u->features == 0 && u->accepted.empty() && u->slam_obs.empty()) {
    RemoveSlamFeatures(u->slam_rejected);
    return;
  }
  const std::vector<int> cols = CalibrationAndCloneColumns();
  for (const auto& f : u->accepted) {
    const MatX Hf = f.H_x(Eigen::all, cols);
    u->A.selfadjointView<Eigen::Lower>().rankUpdate(Hf.transpose());
    u->b.noalias() += Hf.transpose() * f.r;
  }
  MatX Hc(0, cols.size());
  VecX rc(0);
  if (u->rows > 0) CompressNormalEquations(u->A, u->b, &Hc, &rc);
  const int m = static_cast<int>(Hc.rows());
  MatX H = MatX::Zero(m + u->slam_rows, s_.dim());
  VecX r(m + u->slam_rows);
  for (size_t k = 0; k < cols.size(); ++k) H.col(cols[k]).head(m) = Hc.col(static_cast<Eigen::Index>(k));
  r.head(m) = rc;
  int row = m;
  for (const auto& f : u->slam_obs) {
    H.middleRows(row, f.r.size()) = f.H_x;
    r.segment(row, f.r.size()) = f.r;
    row += static_cast<int>(f.r.size());
  }
  const double sigma = msckf_.pixel_sigma / options_.focal_px;
  const VecX dx = JosephUpdate(&s_, H, r, VecX::Constant(r.size(), sigma * sigma));
  AddSlamFeatures(u->inits, dx);
  RemoveSlamFeatures(u->slam_rejected);
  RecordSlamPoints();
  if (points_.size() > 20000) points_.clear();  // bounded memory over long runs
}

double Msckf::Chi2Threshold(int dof) {
  while (static_cast<int>(chi2_.size()) <= dof)
    chi2_.push_back(ChiSquareQuantile(std::max<int>(1, chi2_.size()), msckf_.chi2_probability));
  return chi2_[dof];
}

// At rest: v = 0 and, against the newest clone, no change of position and rotation. False (and
// nothing applied) when the chi-square test says the filter does not believe it is at rest.
bool Msckf::ZeroVelocityUpdate() {
  const bool has_clone = !s_.clones.empty();
  const int m = has_clone ? 9 : 3;
  MatX H = MatX::Zero(m, s_.dim());
  VecX r(m), var(m);
  H.block<3, 3>(0, kVel).setIdentity();
  r.head<3>() = -s_.imu.v_W;
  var.head<3>().setConstant(msckf_.zero_velocity_sigma * msckf_.zero_velocity_sigma);
  if (has_clone) {
    const Clone& c = s_.clones.back();
    const int ci = s_.CloneIndex(static_cast<int>(s_.clones.size()) - 1);
    // Position: p_I - p_c = 0.
    H.block<3, 3>(3, kPos).setIdentity();
    H.block<3, 3>(3, ci + 3) = -Mat3::Identity();
    r.segment<3>(3) = -(s_.imu.p_W - c.T_W_B.t());
    // Rotation: Log(R_c^T R_I) = 0; d/d(dtheta_I) = Jr^-1(e), d/d(dtheta_c) = -Jl^-1(e).
    const Vec3 e = so3::Log(Mat3(c.T_W_B.R().transpose() * s_.imu.R_W_B));
    H.block<3, 3>(6, kTheta) = so3::RightJacobianInverse(e);
    H.block<3, 3>(6, ci) = -so3::LeftJacobianInverse(e);
    r.segment<3>(6) = -e;
    var.segment<3>(3).setConstant(msckf_.zero_motion_sigma_m * msckf_.zero_motion_sigma_m);
    var.segment<3>(6).setConstant(msckf_.zero_motion_sigma_rad * msckf_.zero_motion_sigma_rad);
  }
  MatX S = H * s_.P * H.transpose();
  S.diagonal() += var;
  if (r.dot(S.ldlt().solve(r)) > Chi2Threshold(m)) return false;
  JosephUpdate(&s_, H, r, var);
  return true;
}

}  // namespace dkvins::filter
