#include "filter/filter_state.h"

namespace dkvins::filter {

imu::NavState ImuState::ToNavState() const {
  imu::NavState s;
  s.T_W_B = SE3(R_W_B, p_W);
  s.v_W = v_W;
  s.bg = bg;
  s.ba = ba;
  return s;
}

ImuState ImuState::FromNavState(Timestamp t, const imu::NavState& s) {
  ImuState x;
  x.t = t;
  x.R_W_B = s.T_W_B.R();
  x.p_W = s.T_W_B.t();
  x.v_W = s.v_W;
  x.bg = s.bg;
  x.ba = s.ba;
  return x;
}

ImuState ImuState::Plus(const Eigen::Matrix<double, 15, 1>& d) const {
  ImuState x = *this;
  x.R_W_B = so3::Orthonormalize(R_W_B * so3::Exp(d.segment<3>(kTheta)));
  x.p_W += d.segment<3>(kPos);
  x.v_W += d.segment<3>(kVel);
  x.bg += d.segment<3>(kBg);
  x.ba += d.segment<3>(kBa);
  return x;
}

void FilterState::AugmentClone(Timestamp t_cam, const Vec6& dclone_dtd) {
  const int n = dim();
  // The clone's error is J dx with J = [I_6 0] on the IMU block (+ dclone_dtd on td).
  MatX JP = P.topRows(kCloneDim);
  if (td_in_state) JP += dclone_dtd * P.row(TdIndex());
  MatX Pn = MatX::Zero(n + kCloneDim, n + kCloneDim);
  Pn.topLeftCorner(n, n) = P;
  Pn.block(n, 0, kCloneDim, n) = JP;
  Pn.block(0, n, n, kCloneDim) = JP.transpose();
  Mat6 Pcc = JP.leftCols<kCloneDim>();
  if (td_in_state) Pcc += JP.col(TdIndex()) * dclone_dtd.transpose();
  Pn.block<kCloneDim, kCloneDim>(n, n) = 0.5 * (Pcc + Pcc.transpose());
  P = std::move(Pn);
  const SE3 T(imu.R_W_B, imu.p_W);
  clones.push_back({imu.t, t_cam, T, SE3(imu_fej.R_W_B, imu_fej.p_W)});
}

void FilterState::MarginalizeClone(int i) {
  const int n = dim(), c = CloneIndex(i), tail = n - c - kCloneDim;
  MatX Pn(n - kCloneDim, n - kCloneDim);
  Pn.topLeftCorner(c, c) = P.topLeftCorner(c, c);
  Pn.topRightCorner(c, tail) = P.topRightCorner(c, tail);
  Pn.bottomLeftCorner(tail, c) = P.bottomLeftCorner(tail, c);
  Pn.bottomRightCorner(tail, tail) = P.bottomRightCorner(tail, tail);
  P = std::move(Pn);
  clones.erase(clones.begin() + i);
}

void FilterState::ApplyCorrection(const VecX& dx) {
  imu = imu.Plus(dx.head<kImuDim>());
  if (td_in_state) td += dx(TdIndex());
  for (int c = 0; c < extrinsics_in_state; ++c) {
    const auto d = dx.segment<kCloneDim>(ExtrinsicIndex(c));
    SE3& T = T_B_C[static_cast<size_t>(c)];
    T = SE3(so3::Orthonormalize(T.R() * so3::Exp(d.head<3>())), T.t() + d.tail<3>());
  }
  for (size_t i = 0; i < clones.size(); ++i) {
    const auto d = dx.segment<kCloneDim>(CloneIndex(static_cast<int>(i)));
    SE3& T = clones[i].T_W_B;
    T = SE3(so3::Orthonormalize(T.R() * so3::Exp(d.head<3>())), T.t() + d.tail<3>());
  }
}

}  // namespace dkvins::filter
