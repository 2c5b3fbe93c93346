#include "filter/feature_measurement.h"

#include <Eigen/QR>

namespace dkvins::filter {

bool ProjectFeature(const SE3& T_W_B, const SE3& T_B_C, const Vec3& p_W, Vec2* z, Mat23* J_theta, Mat23* J_p,
                    Mat23* J_f, Mat23* J_ext_theta, Mat23* J_ext_p) {
  const Mat3 R_C_B = T_B_C.R().transpose();
  const Mat3 R_B_W = T_W_B.R().transpose();
  const Vec3 p_B = R_B_W * (p_W - T_W_B.t());
  const Vec3 p_C = R_C_B * (p_B - T_B_C.t());
  if (!(p_C.z() > 1e-6)) return false;
  *z = p_C.head<2>() / p_C.z();
  Mat23 Jz;
  Jz << 1 / p_C.z(), 0, -p_C.x() / (p_C.z() * p_C.z()), 0, 1 / p_C.z(), -p_C.y() / (p_C.z() * p_C.z());
  // R_W_B Exp(dtheta): p_B -> p_B + [p_B]x dtheta.
  if (J_theta) *J_theta = Jz * R_C_B * Hat(p_B);
  if (J_p) *J_p = -Jz * R_C_B * R_B_W;
  if (J_f) *J_f = Jz * R_C_B * R_B_W;
  // R_B_C Exp(dphi): R_C_B -> Exp(-dphi) R_C_B, p_C -> p_C + [p_C]x dphi.
  if (J_ext_theta) *J_ext_theta = Jz * Hat(p_C);
  if (J_ext_p) *J_ext_p = -Jz * R_C_B;
  return true;
}

bool LinearizeFeature(const FilterState& s, const std::vector<FeatureObservation>& obs, const Vec3& p_W,
                      bool first_estimates, FeatureLinearization* out) {
  const int rows = 2 * static_cast<int>(obs.size());
  out->H_x = MatX::Zero(rows, s.dim());
  out->H_f.resize(rows, 3);
  out->r.resize(rows);
  for (size_t k = 0; k < obs.size(); ++k) {
    const FeatureObservation& o = obs[k];
    const Clone& c = s.clones[o.clone];
    const SE3& T_B_C = s.T_B_C.at(static_cast<size_t>(o.cam));
    const SE3 T_W_B = c.PoseAfter(c.T_W_B, o.dt_row);
    Vec2 z;
    Mat23 Jth, Jp, Jf, Jeth, Jep;
    if (!ProjectFeature(T_W_B, T_B_C, p_W, &z, &Jth, &Jp, &Jf, &Jeth, &Jep)) return false;
    if (first_estimates && !ProjectFeature(c.PoseAfter(c.T_W_B_fej, o.dt_row), T_B_C, p_W, &z, &Jth, &Jp, &Jf, &Jeth, &Jep))
      return false;
    if (first_estimates) ProjectFeature(T_W_B, T_B_C, p_W, &z);  // residual at the current estimate
    if (o.dt_row != 0.0) Jth = Jth * so3::Exp(Vec3(c.w_B * o.dt_row)).transpose();
    const int row = 2 * static_cast<int>(k), col = s.CloneIndex(o.clone);
    out->H_x.block<2, 3>(row, col) = Jth;
    out->H_x.block<2, 3>(row, col + 3) = Jp;
    if (o.cam < s.extrinsics_in_state) {
      const int e = s.ExtrinsicIndex(o.cam);
      out->H_x.block<2, 3>(row, e) = Jeth;
      out->H_x.block<2, 3>(row, e + 3) = Jep;
    }
    out->H_f.block<2, 3>(row, 0) = Jf;
    out->r.segment<2>(row) = o.xy - z;
  }
  return true;
}

void ProjectOutFeature(FeatureLinearization* f, FeatureLinearization* seen) {
  const int rows = static_cast<int>(f->r.size());
  Eigen::HouseholderQR<MatX> qr(f->H_f);
  // Q^T [H_x r]: the first 3 rows see the point, the others (the left null space) do not.
  MatX Hr(rows, f->H_x.cols() + 1);
  Hr << f->H_x, f->r;
  Hr.applyOnTheLeft(qr.householderQ().adjoint());
  const MatX QtHf = qr.householderQ().adjoint() * f->H_f;
  if (seen) {
    seen->H_x = Hr.topLeftCorner(3, f->H_x.cols());
    seen->r = Hr.topRightCorner(3, 1);
    seen->H_f = QtHf.topRows(3);
  }
  f->H_x = Hr.bottomLeftCorner(rows - 3, f->H_x.cols());
  f->r = Hr.bottomRightCorner(rows - 3, 1);
  f->H_f = QtHf.bottomRows(rows - 3);
}

}  // namespace dkvins::filter
