#include "backend/imu_factor.h"

#include <stdexcept>

#include "backend/parameter_blocks.h"
#include "core/lie.h"

namespace dkvins::backend {

using imu::kIdxBa;
using imu::kIdxBg;
using imu::kIdxP;
using imu::kIdxR;
using imu::kIdxV;

ImuFactor::ImuFactor(std::shared_ptr<const imu::Preintegration> preintegration, const Eigen::Vector3d& gravity_W)
    : pre_(std::move(preintegration)), g_(gravity_W) {
  if (!pre_) throw std::invalid_argument("ImuFactor: null preintegration");
}

// Jacobian derivation (tangent perturbations: t + d_t, R Exp(d_phi); speed/bias additive).
// Notation: T = t_j - t_i, y_p = R_i^T (p_j - p_i - v_i T - g T^2/2), y_v = R_i^T (v_j - v_i - g T),
// dbg = bg_i - bg_lin, Jx_b = bias Jacobians of the preintegration, E = dR_c^T R_i^T R_j,
// dR_c = dR Exp(J_R_bg dbg), r_q = Log(E), Jr^-1 = RightJacobianInverse(r_q).
//  * R_i -> R_i Exp(phi): R_i^T x -> (I - [phi]x) R_i^T x = y + [y]x phi
//      => d r_p / d phi_i = [y_p]x,  d r_v / d phi_i = [y_v]x.
//    E -> dR_c^T Exp(-phi) R_i^T R_j = E Exp(-(R_j^T R_i) phi)  (Exp(a) M = M Exp(M^T a))
//      => d r_q / d phi_i = -Jr^-1 R_j^T R_i.
//  * R_j -> R_j Exp(phi): E Exp(phi) => d r_q / d phi_j = Jr^-1.
//  * p_i, p_j: d r_p / d t_i = -R_i^T, d r_p / d t_j = R_i^T.
//  * v_i: d r_p = -R_i^T T, d r_v = -R_i^T; v_j: d r_v = R_i^T.
//  * bg_i: dR_c -> dR Exp(J_R_bg (dbg + d)) ~= dR_c Exp(Jr(J_R_bg dbg) J_R_bg d), so
//      E -> Exp(-u) E = E Exp(-E^T u)  => d r_q / d bg_i = -Jr^-1 E^T Jr(J_R_bg dbg) J_R_bg;
//    d r_p / d bg_i = -J_p_bg, d r_v / d bg_i = -J_v_bg; ba_i likewise with J_p_ba, J_v_ba.
//  * r_bg = bg_j - bg_i, r_ba = ba_j - ba_i: -I for i, +I for j.
// All blocks are then multiplied by the square-root information S.
bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const imu::Preintegration& pre = *pre_;
  imu::NavState si, sj;
  si.T_W_B = PoseFromBlock(parameters[0]);
  sj.T_W_B = PoseFromBlock(parameters[2]);
  Eigen::Map<const Eigen::Matrix<double, 9, 1>> sbi(parameters[1]), sbj(parameters[3]);
  si.v_W = sbi.segment<3>(0);
  si.bg = sbi.segment<3>(3);
  si.ba = sbi.segment<3>(6);
  sj.v_W = sbj.segment<3>(0);
  sj.bg = sbj.segment<3>(3);
  sj.ba = sbj.segment<3>(6);

  const imu::Vec15 r = pre.Evaluate(si, sj, g_);
  const imu::Mat15& S = pre.sqrt_information();
  Eigen::Map<imu::Vec15> res(residuals);
  res = S * r;
  if (!jacobians) return true;

  const double T = pre.dt();
  const Mat3 Ri = si.T_W_B.R();
  const Mat3 Rj = sj.T_W_B.R();
  const Mat3 RiT = Ri.transpose();
  const Vec3 y_p = RiT * (sj.T_W_B.t() - si.T_W_B.t() - si.v_W * T - 0.5 * g_ * T * T);
  const Vec3 y_v = RiT * (sj.v_W - si.v_W - g_ * T);
  const Vec3 r_q = r.segment<3>(kIdxR);
  const Mat3 Jr_inv = so3::RightJacobianInverse(r_q);
  const Mat3 E = so3::Exp(r_q);
  const Mat3 J_R_bg = pre.J_R_bg();
  const Vec3 dbg = si.bg - pre.bg_lin();
  const Mat3 I = Mat3::Identity();

  using Jac7 = Eigen::Matrix<double, 15, 7, Eigen::RowMajor>;
  using Jac9 = Eigen::Matrix<double, 15, 9, Eigen::RowMajor>;
  if (jacobians[0]) {
    Eigen::Matrix<double, 15, 6> J = Eigen::Matrix<double, 15, 6>::Zero();
    J.block<3, 3>(kIdxP, 0) = -RiT;
    J.block<3, 3>(kIdxP, 3) = Hat(y_p);
    J.block<3, 3>(kIdxR, 3) = -Jr_inv * Rj.transpose() * Ri;
    J.block<3, 3>(kIdxV, 3) = Hat(y_v);
    Eigen::Map<Jac7> out(jacobians[0]);
    out.leftCols<6>() = S * J;
    out.col(6).setZero();
  }
  if (jacobians[1]) {
    Eigen::Matrix<double, 15, 9> J = Eigen::Matrix<double, 15, 9>::Zero();
    J.block<3, 3>(kIdxP, 0) = -RiT * T;
    J.block<3, 3>(kIdxP, 3) = -pre.J_p_bg();
    J.block<3, 3>(kIdxP, 6) = -pre.J_p_ba();
    J.block<3, 3>(kIdxR, 3) = -Jr_inv * E.transpose() * so3::RightJacobian(J_R_bg * dbg) * J_R_bg;
    J.block<3, 3>(kIdxV, 0) = -RiT;
    J.block<3, 3>(kIdxV, 3) = -pre.J_v_bg();
    J.block<3, 3>(kIdxV, 6) = -pre.J_v_ba();
    J.block<3, 3>(kIdxBg, 3) = -I;
    J.block<3, 3>(kIdxBa, 6) = -I;
    Eigen::Map<Jac9> out(jacobians[1]);
    out = S * J;
  }
  if (jacobians[2]) {
    Eigen::Matrix<double, 15, 6> J = Eigen::Matrix<double, 15, 6>::Zero();
    J.block<3, 3>(kIdxP, 0) = RiT;
    J.block<3, 3>(kIdxR, 3) = Jr_inv;
    Eigen::Map<Jac7> out(jacobians[2]);
    out.leftCols<6>() = S * J;
    out.col(6).setZero();
  }
  if (jacobians[3]) {
    Eigen::Matrix<double, 15, 9> J = Eigen::Matrix<double, 15, 9>::Zero();
    J.block<3, 3>(kIdxV, 0) = RiT;
    J.block<3, 3>(kIdxBg, 3) = I;
    J.block<3, 3>(kIdxBa, 6) = I;
    Eigen::Map<Jac9> out(jacobians[3]);
    out = S * J;
  }
  return true;
}

}  // namespace dkvins::backend
