#include "filter/filter_state.h"

#include <stdexcept>

namespace dkvins::filter {
namespace {

// Removes rows and columns [start, start + size) of the symmetric P.
void RemoveBlock(MatX* P, int start, int size) {
  const int n = static_cast<int>(P->rows()), tail = n - start - size;
  MatX Pn(n - size, n - size);
  Pn.topLeftCorner(start, start) = P->topLeftCorner(start, start);
  Pn.topRightCorner(start, tail) = P->topRightCorner(start, tail);
  Pn.bottomLeftCorner(tail, start) = P->bottomLeftCorner(tail, start);
  Pn.bottomRightCorner(tail, tail) = P->bottomRightCorner(tail, tail);
  *P = std::move(Pn);
}

}  // namespace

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
  for (SlamFeature& f : slam) {
    if (f.anchor == i) throw std::logic_error("MarginalizeClone: a SLAM feature is still anchored in the clone");
    if (f.anchor > i) --f.anchor;
  }
  RemoveBlock(&P, CloneIndex(i), kCloneDim);
  clones.erase(clones.begin() + i);
}

void FilterState::AddSlamFeatures(const std::vector<SlamFeature>& f, const MatX& P_fx, const MatX& P_ff) {
  const int n = dim(), at = SlamIndex(static_cast<int>(slam.size())), k = kSlamDim * static_cast<int>(f.size());
  const int tail = n - at;  // the clones
  MatX Pn(n + k, n + k);
  Pn.topLeftCorner(at, at) = P.topLeftCorner(at, at);
  Pn.topRightCorner(at, tail) = P.topRightCorner(at, tail);
  Pn.bottomLeftCorner(tail, at) = P.bottomLeftCorner(tail, at);
  Pn.bottomRightCorner(tail, tail) = P.bottomRightCorner(tail, tail);
  Pn.block(at, 0, k, at) = P_fx.leftCols(at);
  Pn.block(at, at + k, k, tail) = P_fx.rightCols(tail);
  Pn.block(0, at, at, k) = P_fx.leftCols(at).transpose();
  Pn.block(at + k, at, tail, k) = P_fx.rightCols(tail).transpose();
  Pn.block(at, at, k, k) = 0.5 * (P_ff + P_ff.transpose());
  P = std::move(Pn);
  slam.insert(slam.end(), f.begin(), f.end());
}

void FilterState::RemoveSlamFeature(int j) {
  RemoveBlock(&P, SlamIndex(j), kSlamDim);
  slam.erase(slam.begin() + j);
}

void FilterState::ApplyCorrection(const VecX& dx) {
  imu = imu.Plus(dx.head<kImuDim>());
  if (td_in_state) td += dx(TdIndex());
  for (int c = 0; c < extrinsics_in_state; ++c) {
    const auto d = dx.segment<kCloneDim>(ExtrinsicIndex(c));
    SE3& T = T_B_C[static_cast<size_t>(c)];
    T = SE3(so3::Orthonormalize(T.R() * so3::Exp(d.head<3>())), T.t() + d.tail<3>());
  }
  for (size_t j = 0; j < slam.size(); ++j) slam[j].abr += dx.segment<kSlamDim>(SlamIndex(static_cast<int>(j)));
  for (size_t i = 0; i < clones.size(); ++i) {
    const auto d = dx.segment<kCloneDim>(CloneIndex(static_cast<int>(i)));
    SE3& T = clones[i].T_W_B;
    T = SE3(so3::Orthonormalize(T.R() * so3::Exp(d.head<3>())), T.t() + d.tail<3>());
  }
}

}  // namespace dkvins::filter
