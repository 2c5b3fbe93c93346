#include "map/splat_projection.h"

#include <algorithm>
#include <cmath>

namespace dkvins::map {
namespace {

// The 2D covariance entries (s00, s01, s11) of the splat.
struct Cov2 {
  double s00, s01, s11;
};

Cov2 ProjectCovariance(const Mat23& J, const Mat3& cov_C, double dilation) {
  const Eigen::Matrix2d c = J * cov_C * J.transpose();
  return {c(0, 0) + dilation, c(0, 1), c(1, 1) + dilation};
}

// World-frame vector from the camera centre to the mean (the SH direction, not normalized).
Vec3 ViewDirection(const Gaussian& g, const View& view) {
  return g.mean() + view.T_C_W.R().transpose() * view.T_C_W.t();
}

}  // namespace

Splat2D ProjectGaussian(const Gaussian& g, const View& view, const RasterOptions& o, const ColourModel& cm) {
  Splat2D s;
  const Vec3 p_C = view.T_C_W * g.mean();
  if (p_C.z() < o.near_plane) return s;
  // Cheap frustum test before the covariance: the mean's direction within 1.5x the view's
  // half-angles (pinhole; distorted models are tested after projection).
  if (!view.camera) {
    const Pinhole& k = view.pinhole;
    const double tx = 1.5 * std::max(k.cx + 1, k.width - k.cx) / k.fx, ty = 1.5 * std::max(k.cy + 1, k.height - k.cy) / k.fy;
    if (std::abs(p_C.x()) > tx * p_C.z() || std::abs(p_C.y()) > ty * p_C.z()) return s;
  }
  Vec2 uv;
  Mat23 J;
  if (!ProjectPoint(view, p_C, &uv, &J, nullptr)) return s;
  const Mat3 W = view.T_C_W.R();
  const Mat3 M = CovarianceFactor(g);
  const Mat3 cov_C = W * M * M.transpose() * W.transpose();
  const Cov2 c = ProjectCovariance(J, cov_C, o.dilation);
  const double det = c.s00 * c.s11 - c.s01 * c.s01;
  if (!(det > 0)) return s;
  const double mid = 0.5 * (c.s00 + c.s11);
  const double lambda_max = mid + std::sqrt(std::max(0.1, mid * mid - det));
  const double radius = std::ceil(o.radius_sigmas * std::sqrt(lambda_max));
  const int ts = o.tile_size;
  const int ntx = (view.width() + ts - 1) / ts, nty = (view.height() + ts - 1) / ts;
  s.tile_x0 = std::max(0, static_cast<int>(std::floor((uv.x() - radius) / ts)));
  s.tile_y0 = std::max(0, static_cast<int>(std::floor((uv.y() - radius) / ts)));
  s.tile_x1 = std::min(ntx - 1, static_cast<int>(std::floor((uv.x() + radius) / ts)));
  s.tile_y1 = std::min(nty - 1, static_cast<int>(std::floor((uv.y() + radius) / ts)));
  if (s.tile_x0 > s.tile_x1 || s.tile_y0 > s.tile_y1) return s;
  s.visible = true;
  s.uv = uv;
  s.radius = radius;
  s.depth = p_C.z();
  s.conic[0] = c.s11 / det;
  s.conic[1] = -c.s01 / det;
  s.conic[2] = c.s00 / det;
  s.opacity = g.opacity();
  if (cm.sh_degree == 0) {
    for (int k = 0; k < 3; ++k) s.colour[k] = g.colour(k);
  } else {
    bool clamped[3];
    ShColour(cm.sh_degree, cm.channels, &g.p[kColour], g.sh_rest, ViewDirection(g, view), s.colour, clamped);
  }
  return s;
}

void ProjectGaussianBackward(const Gaussian& g, const View& view, const RasterOptions& o, const Splat2DGrad& d2,
                             GaussianGrad* grad, Vec6* g_pose, const ColourModel& cm, double* g_rest) {
  GaussianGrad& out = *grad;
  const Vec3 p_C = view.T_C_W * g.mean();
  Vec2 uv;
  Mat23 J;
  std::array<Mat23, 3> dJ;
  if (!ProjectPoint(view, p_C, &uv, &J, &dJ)) return;
  const Mat3 W = view.T_C_W.R();
  const Quat q = g.rotation();
  const Mat3 R = q.toRotationMatrix();
  const Vec3 scale = g.scale();
  const Mat3 M = R * scale.asDiagonal();
  const Mat3 cov_C = W * M * M.transpose() * W.transpose();
  const Cov2 c = ProjectCovariance(J, cov_C, o.dilation);
  const double det = c.s00 * c.s11 - c.s01 * c.s01;

  // Colour and opacity. With SH: v = mean - centre, centre = -W^T t; the pose's left
  // perturbation moves the centre by -W^T rho, so dL/d rho gets W dL/dv.
  Vec3 g_dir = Vec3::Zero();
  if (cm.sh_degree == 0) {
    for (int k = 0; k < 3; ++k) out[kColour + k] += d2.colour[k];
  } else {
    const Vec3 v = ViewDirection(g, view);
    double colour[3];
    bool clamped[3];
    ShColour(cm.sh_degree, cm.channels, &g.p[kColour], g.sh_rest, v, colour, clamped);
    for (int k = 0; k < cm.channels; ++k)
      if (!clamped[k]) out[kColour + k] += d2.colour[k];
    double scratch[3 * ShRestPerChannel(kMaxShDegree)] = {};
    g_dir = ShColourBackward(cm.sh_degree, cm.channels, g.sh_rest, v, d2.colour, clamped, g_rest ? g_rest : scratch);
  }
  const double op = g.opacity();
  out[kOpacity] += d2.opacity * op * (1.0 - op);

  // conic (a, b, c) = (s11, -s01, s00) / det  ->  d / d (s00, s01, s11).
  const double a = c.s11 / det, b = -c.s01 / det, cc = c.s00 / det;
  const double ga = d2.conic[0], gb = d2.conic[1], gc = d2.conic[2];
  // d det = s11 ds00 + s00 ds11 - 2 s01 ds01; d(x/det) = dx/det - x ddet/det^2.
  const double gdet = -(ga * a + gb * b + gc * cc) / det;
  const double g00 = gc / det + gdet * c.s11;
  const double g11 = ga / det + gdet * c.s00;
  const double g01 = -gb / det + gdet * (-2.0 * c.s01);

  // s_ij = J_i cov_C J_j^T: gradient on cov_C (full matrix) and on the rows of J.
  const Eigen::RowVector3d J0 = J.row(0), J1 = J.row(1);
  const Mat3 g_covC = g00 * J0.transpose() * J0 + g01 * J0.transpose() * J1 + g11 * J1.transpose() * J1;
  Mat23 g_J;
  g_J.row(0) = 2 * g00 * J0 * cov_C + g01 * J1 * cov_C;
  g_J.row(1) = 2 * g11 * J1 * cov_C + g01 * J0 * cov_C;

  // Position: through uv and through J.
  Vec3 g_p = J.transpose() * d2.uv;
  for (int k = 0; k < 3; ++k) g_p[k] += (g_J.array() * dJ[k].array()).sum();
  Vec3 g_mean = W.transpose() * g_p;
  if (cm.sh_degree > 0) g_mean += g_dir;
  for (int k = 0; k < 3; ++k) out[kMean + k] += g_mean[k];
  if (g_pose) {
    if (cm.sh_degree > 0) g_pose->head<3>() += W * g_dir;
    // d p_C = rho + phi x p_C: g_rho = g_p, g_phi = p_C x g_p. d C = Hat(phi) C + C Hat(phi)^T:
    // dL = tr(G^T dC) = tr(A Hat(phi)) with A = C (G + G^T), whose vee part gives g_phi.
    const Mat3 A = cov_C * (g_covC + g_covC.transpose());
    const Vec3 g_phi_cov(A(1, 2) - A(2, 1), A(2, 0) - A(0, 2), A(0, 1) - A(1, 0));
    g_pose->head<3>() += g_p;
    g_pose->tail<3>() += p_C.cross(g_p) + g_phi_cov;
  }

  // cov_C = W Sigma W^T, Sigma = M M^T, M = R S.
  const Mat3 g_Sigma = W.transpose() * g_covC * W;
  const Mat3 g_M = (g_Sigma + g_Sigma.transpose()) * M;
  const Mat3 g_R = g_M * scale.asDiagonal();
  for (int j = 0; j < 3; ++j) out[kLogScale + j] += scale[j] * g_M.col(j).dot(R.col(j));
  const std::array<Mat3, 4> dR = RotationMatrixDerivatives(q);
  Vec4 g_qhat;
  for (int k = 0; k < 4; ++k) g_qhat[k] = (g_R.array() * dR[k].array()).sum();
  // Through the normalization q_hat = q / |q|.
  const Vec4 qraw(g.p[kRotation], g.p[kRotation + 1], g.p[kRotation + 2], g.p[kRotation + 3]);
  const double n = qraw.norm();
  const Vec4 qhat = qraw / n;
  const Vec4 g_q = (g_qhat - qhat * qhat.dot(g_qhat)) / n;
  for (int k = 0; k < 4; ++k) out[kRotation + k] += g_q[k];
}

}  // namespace dkvins::map
