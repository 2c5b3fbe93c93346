#include "filter/slam_feature.h"

namespace dkvins::filter {

Vec3 AnchoredPoint(const Vec3& abr, Mat3* J) {
  const double rho = abr.z();
  if (J) *J << 1 / rho, 0, -abr.x() / (rho * rho), 0, 1 / rho, -abr.y() / (rho * rho), 0, 0, -1 / (rho * rho);
  return Vec3(abr.x(), abr.y(), 1.0) / rho;
}

Vec3 InverseDepthOf(const Vec3& p, Mat3* J) {
  const double z = p.z();
  if (J) *J << 1 / z, 0, -p.x() / (z * z), 0, 1 / z, -p.y() / (z * z), 0, 0, -1 / (z * z);
  return Vec3(p.x() / z, p.y() / z, 1 / z);
}

Vec3 SlamFeatureWorld(const SE3& T_W_Ba, const SE3& T_B_C0, const Vec3& abr, SlamPointJacobians* J) {
  Mat3 J_pA;
  const Vec3 p_A = AnchoredPoint(abr, &J_pA);
  const Vec3 p_Ba = T_B_C0.R() * p_A + T_B_C0.t();
  const Mat3 R = T_W_Ba.R();
  if (J) {
    J->anchor_theta = -R * Hat(p_Ba);  // R Exp(dtheta) p_Ba
    J->anchor_p = Mat3::Identity();
    J->abr = R * T_B_C0.R() * J_pA;
    J->ext_theta = -R * T_B_C0.R() * Hat(p_A);  // R_B_C0 Exp(dphi) p_A
    J->ext_p = R;
  }
  return R * p_Ba + T_W_Ba.t();
}

AnchorChange ChangeAnchorJacobians(const SE3& T_W_Ba, const SE3& T_W_Bb, const SE3& T_B_C0, const Vec3& abr) {
  AnchorChange out;
  SlamPointJacobians Jw;
  const Vec3 p_W = SlamFeatureWorld(T_W_Ba, T_B_C0, abr, &Jw);
  const Mat3 R_C_B = T_B_C0.R().transpose(), R_Bb_W = T_W_Bb.R().transpose();
  const Vec3 p_Bb = R_Bb_W * (p_W - T_W_Bb.t());
  const Vec3 p_C = R_C_B * (p_Bb - T_B_C0.t());
  if (!(p_C.z() > 1e-6)) return out;
  Mat3 J_inv;
  out.abr = InverseDepthOf(p_C, &J_inv);
  const Mat3 M = J_inv * R_C_B * R_Bb_W;  // d abr_b / d p_W
  out.J_abr = M * Jw.abr;
  out.J_a << M * Jw.anchor_theta, M * Jw.anchor_p;
  // R_W_Bb Exp(dtheta): p_Bb -> p_Bb + [p_Bb]x dtheta; p_W_Bb + dp: p_Bb -> p_Bb - R_Bb_W dp.
  out.J_b << J_inv * R_C_B * Hat(p_Bb), -M;
  // Camera 0's extrinsics enter twice: through p_W and through the new anchor's camera.
  out.J_ext << M * Jw.ext_theta + J_inv * Hat(p_C), M * Jw.ext_p - J_inv * R_C_B;
  out.ok = true;
  return out;
}

bool ChangeAnchor(FilterState* s, int j, int b, bool first_estimates, bool hold_extrinsic_translations) {
  SlamFeature& f = s->slam[static_cast<size_t>(j)];
  const Clone& ca = s->clones[static_cast<size_t>(f.anchor)];
  const Clone& cb = s->clones[static_cast<size_t>(b)];
  const SE3& T_B_C0 = s->T_B_C.at(0);
  const AnchorChange now = ChangeAnchorJacobians(ca.T_W_B, cb.T_W_B, T_B_C0, f.abr);
  const AnchorChange fej = ChangeAnchorJacobians(ca.T_W_B_fej, cb.T_W_B_fej, T_B_C0, f.abr_fej);
  if (!now.ok || !fej.ok) return false;
  const AnchorChange& J = first_estimates ? fej : now;
  // New feature error = A dx: A is the identity elsewhere, these columns on the feature's rows.
  const int n = s->dim(), fi = s->SlamIndex(j);
  MatX A = MatX::Zero(kSlamDim, n);
  A.middleCols<3>(fi) = J.J_abr;
  A.middleCols<6>(s->CloneIndex(f.anchor)) += J.J_a;
  A.middleCols<6>(s->CloneIndex(b)) += J.J_b;
  if (s->extrinsics_in_state > 0) {
    const int e = s->ExtrinsicIndex(0);
    A.middleCols<3>(e) += J.J_ext.leftCols<3>();
    // A held translation must stay uncorrelated, else the updates move it through P.
    if (!hold_extrinsic_translations) A.middleCols<3>(e + 3) += J.J_ext.rightCols<3>();
  }
  const MatX AP = A * s->P;  // 3 x n
  const Mat3 Pff = AP * A.transpose();
  s->P.middleRows(fi, kSlamDim) = AP;
  s->P.middleCols(fi, kSlamDim) = AP.transpose();
  s->P.block<3, 3>(fi, fi) = 0.5 * (Pff + Pff.transpose());
  f.abr = now.abr;
  f.abr_fej = fej.abr;
  f.anchor = b;
  return true;
}

bool LinearizeSlamFeature(const FilterState& s, const SlamFeature& f, const std::vector<FeatureObservation>& obs,
                          bool first_estimates, FeatureLinearization* out) {
  const int rows = 2 * static_cast<int>(obs.size());
  out->H_x = MatX::Zero(rows, s.dim());
  out->H_f.resize(rows, 3);
  out->r.resize(rows);
  const Clone& anchor = s.clones.at(static_cast<size_t>(f.anchor));
  const SE3& T_B_C0 = s.T_B_C.at(0);
  const Vec3 p_W = SlamFeatureWorld(anchor.T_W_B, T_B_C0, f.abr);
  SlamPointJacobians Jw;
  const Vec3 p_W_lin = first_estimates ? SlamFeatureWorld(anchor.T_W_B_fej, T_B_C0, f.abr_fej, &Jw)
                                       : SlamFeatureWorld(anchor.T_W_B, T_B_C0, f.abr, &Jw);
  const int ai = s.CloneIndex(f.anchor);
  for (size_t k = 0; k < obs.size(); ++k) {
    const FeatureObservation& o = obs[k];
    const Clone& c = s.clones.at(static_cast<size_t>(o.clone));
    const SE3& T_B_C = s.T_B_C.at(static_cast<size_t>(o.cam));
    Vec2 z;
    Mat23 Jth, Jp, Jf, Jeth, Jep;
    if (!ProjectFeature(c.PoseAfter(first_estimates ? c.T_W_B_fej : c.T_W_B, o.dt_row), T_B_C, p_W_lin, &z, &Jth,
                        &Jp, &Jf, &Jeth, &Jep))
      return false;
    if (!ProjectFeature(c.PoseAfter(c.T_W_B, o.dt_row), T_B_C, p_W, &z)) return false;
    if (o.dt_row != 0.0) Jth = Jth * so3::Exp(Vec3(c.w_B * o.dt_row)).transpose();
    const int row = 2 * static_cast<int>(k), col = s.CloneIndex(o.clone);
    out->H_x.block<2, 3>(row, col) += Jth;
    out->H_x.block<2, 3>(row, col + 3) += Jp;
    out->H_x.block<2, 3>(row, ai) += Jf * Jw.anchor_theta;
    out->H_x.block<2, 3>(row, ai + 3) += Jf * Jw.anchor_p;
    if (o.cam < s.extrinsics_in_state) {
      const int e = s.ExtrinsicIndex(o.cam);
      out->H_x.block<2, 3>(row, e) += Jeth;
      out->H_x.block<2, 3>(row, e + 3) += Jep;
    }
    if (s.extrinsics_in_state > 0) {
      const int e0 = s.ExtrinsicIndex(0);
      out->H_x.block<2, 3>(row, e0) += Jf * Jw.ext_theta;
      out->H_x.block<2, 3>(row, e0 + 3) += Jf * Jw.ext_p;
    }
    out->H_f.block<2, 3>(row, 0) = Jf * Jw.abr;
    out->r.segment<2>(row) = o.xy - z;
  }
  return true;
}

}  // namespace dkvins::filter
