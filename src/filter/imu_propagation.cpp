#include "filter/imu_propagation.h"

#include "core/error.h"

namespace dkvins::filter {

ImuState StepImu(const ImuState& x, const ImuSample& a, const ImuSample& b, const ImuNoise& noise, Mat15* Phi,
                 Mat15* Q) {
  const double dt = ToSeconds(b.t - a.t);
  const Vec3 w = 0.5 * (a.gyro + b.gyro) - x.bg;
  const Vec3 f = 0.5 * (a.accel + b.accel) - x.ba;
  const Mat3 dR = so3::Exp(w * dt);
  const Mat3 M = so3::Exp(0.5 * w * dt);
  const Mat3 RM = x.R_W_B * M;
  const Vec3 a_W = RM * f + GravityW();
  ImuState y = x;
  y.t = b.t;
  y.R_W_B = x.R_W_B * dR;
  y.v_W = x.v_W + a_W * dt;
  y.p_W = x.p_W + x.v_W * dt + 0.5 * a_W * dt * dt;
  if (!Phi && !Q) return y;

  // d a_W / d(dtheta), d(dbg), d(dba)
  const Mat3 A_th = -x.R_W_B * Hat(M * f);
  const Mat3 A_bg = RM * Hat(f) * so3::RightJacobian(0.5 * w * dt) * (0.5 * dt);
  const Mat3 A_ba = -RM;
  Mat15 F = Mat15::Identity();
  F.block<3, 3>(kTheta, kTheta) = dR.transpose();
  F.block<3, 3>(kTheta, kBg) = -so3::RightJacobian(w * dt) * dt;
  F.block<3, 3>(kVel, kTheta) = A_th * dt;
  F.block<3, 3>(kVel, kBg) = A_bg * dt;
  F.block<3, 3>(kVel, kBa) = A_ba * dt;
  F.block<3, 3>(kPos, kTheta) = 0.5 * A_th * dt * dt;
  F.block<3, 3>(kPos, kVel) = Mat3::Identity() * dt;
  F.block<3, 3>(kPos, kBg) = 0.5 * A_bg * dt * dt;
  F.block<3, 3>(kPos, kBa) = 0.5 * A_ba * dt * dt;
  if (Phi) *Phi = F;
  if (Q && dt > 0) {
    // White noise enters like the bias errors (rows theta, p, v of the bias columns).
    Eigen::Matrix<double, 15, 12> G = Eigen::Matrix<double, 15, 12>::Zero();
    G.block<9, 3>(0, 0) = F.block<9, 3>(0, kBg);
    G.block<9, 3>(0, 3) = F.block<9, 3>(0, kBa);
    G.block<3, 3>(kBg, 6).setIdentity();
    G.block<3, 3>(kBa, 9).setIdentity();
    Eigen::Matrix<double, 12, 1> q;
    q << Vec3::Constant(noise.gyro_noise_density * noise.gyro_noise_density / dt),
        Vec3::Constant(noise.accel_noise_density * noise.accel_noise_density / dt),
        Vec3::Constant(noise.gyro_random_walk * noise.gyro_random_walk * dt),
        Vec3::Constant(noise.accel_random_walk * noise.accel_random_walk * dt);
    *Q = G * q.asDiagonal() * G.transpose();
  } else if (Q) {
    Q->setZero();
  }
  return y;
}

ImuPropagation PropagateImu(const ImuState& x, const ImuSamples& samples, const ImuNoise& noise) {
  ImuPropagation r;
  r.state = x;
  for (size_t i = 1; i < samples.size(); ++i) {
    if (samples[i].t < samples[i - 1].t) throw Error("filter: IMU samples out of order in propagation");
    Mat15 F, Qk;
    r.state = StepImu(r.state, samples[i - 1], samples[i], noise, &F, &Qk);
    r.Phi = F * r.Phi;
    r.Q = F * r.Q * F.transpose() + Qk;
  }
  return r;
}

void ApplyFirstEstimates(const ImuState& s, const ImuState& e, Mat15* Phi) {
  const double dt = ToSeconds(e.t - s.t);
  const Vec3 g = GravityW();
  Phi->block<3, 3>(kTheta, kTheta) = e.R_W_B.transpose() * s.R_W_B;
  Phi->block<3, 3>(kVel, kTheta) = -Hat(e.v_W - s.v_W - g * dt) * s.R_W_B;
  Phi->block<3, 3>(kPos, kTheta) = -Hat(e.p_W - s.p_W - s.v_W * dt - 0.5 * g * dt * dt) * s.R_W_B;
}

Vec6 CloneTimeJacobian(const ImuState& x, const Vec3& gyro) {
  Vec6 J;
  J << gyro - x.bg, x.v_W;
  return J;
}

Eigen::Matrix<double, 15, 4> ImuNullspace(const ImuState& x) {
  // A global translation moves p only; a yaw alpha about world z gives
  // dtheta = R^T z alpha, dp = -[p]x z alpha, dv = -[v]x z alpha.
  Eigen::Matrix<double, 15, 4> N = Eigen::Matrix<double, 15, 4>::Zero();
  const Vec3 z = Vec3::UnitZ();
  N.block<3, 3>(kPos, 0).setIdentity();
  N.block<3, 1>(kTheta, 3) = x.R_W_B.transpose() * z;
  N.block<3, 1>(kPos, 3) = -Hat(x.p_W) * z;
  N.block<3, 1>(kVel, 3) = -Hat(x.v_W) * z;
  return N;
}

}  // namespace dkvins::filter
