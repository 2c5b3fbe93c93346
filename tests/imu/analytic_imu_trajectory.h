// A smooth analytic body trajectory with exact IMU readings, for preintegration tests.
//   p(t)   = sinusoids per axis;   R(t) = Exp(phi(t)), phi(t) sinusoidal
//   omega_B = Jr(phi) phi_dot      (since Exp(phi + phi_dot dt) = Exp(phi) Exp(Jr phi_dot dt))
//   f_B     = R^T (p_ddot - g)     (specific force; reads +9.81 up at rest)
#pragma once
#include <cmath>

#include "core/lie.h"
#include "core/measurements.h"
#include "core/time.h"
#include "imu/nav_state.h"

namespace dkvins::test {

struct AnalyticImuTrajectory {
  Vec3 bg = Vec3(0.01, -0.02, 0.015);
  Vec3 ba = Vec3(0.1, 0.05, -0.08);
  Vec3 g = GravityW();

  static Vec3 Phi(double t) { return Vec3(0.4 * std::sin(1.3 * t), 0.3 * std::cos(0.9 * t), 0.6 * std::sin(0.5 * t)); }
  static Vec3 PhiDot(double t) {
    return Vec3(0.4 * 1.3 * std::cos(1.3 * t), -0.3 * 0.9 * std::sin(0.9 * t), 0.6 * 0.5 * std::cos(0.5 * t));
  }
  static Vec3 Pos(double t) {
    return Vec3(2.0 * std::sin(0.8 * t), 1.5 * std::cos(1.1 * t), 0.5 * std::sin(1.7 * t) + 1.0);
  }
  static Vec3 Vel(double t) {
    return Vec3(2.0 * 0.8 * std::cos(0.8 * t), -1.5 * 1.1 * std::sin(1.1 * t), 0.5 * 1.7 * std::cos(1.7 * t));
  }
  static Vec3 Acc(double t) {
    return Vec3(-2.0 * 0.64 * std::sin(0.8 * t), -1.5 * 1.21 * std::cos(1.1 * t), -0.5 * 2.89 * std::sin(1.7 * t));
  }

  imu::NavState State(Timestamp t_ns) const {
    const double t = ToSeconds(t_ns);
    imu::NavState s;
    s.T_W_B = SE3(so3::ExpQuat(Phi(t)), Pos(t));
    s.v_W = Vel(t);
    s.bg = bg;
    s.ba = ba;
    return s;
  }

  // Exact reading (true signal + constant biases) at t.
  ImuSample Sample(Timestamp t_ns) const {
    const double t = ToSeconds(t_ns);
    const Vec3 phi = Phi(t);
    ImuSample s;
    s.t = t_ns;
    s.gyro = so3::RightJacobian(phi) * PhiDot(t) + bg;
    s.accel = so3::Exp(phi).transpose() * (Acc(t) - g) + ba;
    return s;
  }

  // Samples every step_ns from t0 to t1 (t1 included when on the grid).
  ImuSamples Samples(Timestamp t0, Timestamp t1, Timestamp step_ns) const {
    ImuSamples out;
    for (Timestamp t = t0; t <= t1; t += step_ns) out.push_back(Sample(t));
    return out;
  }
};

}  // namespace dkvins::test
