#include "sim/motion_model.h"

#include <cmath>
#include <random>

namespace dkvins::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

Mat3 Rx(double a) {
  Mat3 R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}
Mat3 Ry(double a) {
  Mat3 R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}
Mat3 Rz(double a) {
  Mat3 R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}

}  // namespace

void Signal::Eval(double s, double* f, double* df, double* ddf) const {
  double v = c0 + c1 * s, d = c1, dd = 0.0;
  for (const Term& t : terms) {
    const double arg = t.frequency * s + t.phase;
    const double sn = std::sin(arg), cs = std::cos(arg);
    v += t.amplitude * sn;
    d += t.amplitude * t.frequency * cs;
    dd -= t.amplitude * t.frequency * t.frequency * sn;
  }
  *f = v;
  *df = d;
  *ddf = dd;
}

Mat3 MotionModel::R_F_B() {
  // Columns: body axes in F. Body x = up, body y = right (-F y), body z = forward.
  Mat3 R;
  R.col(0) = Vec3(0, 0, 1);
  R.col(1) = Vec3(0, -1, 0);
  R.col(2) = Vec3(1, 0, 0);
  return R;
}

MotionModel::MotionModel(TrajectoryKind kind, double duration_s, std::uint32_t seed, double static_s,
                         double blend_s)
    : duration_(duration_s), static_(static_s), blend_(blend_s) {
  std::mt19937 rng(seed * 2654435761u + 17u);
  std::uniform_real_distribution<double> ph(0.0, 2.0 * kPi);
  auto S = [&](double c0, double c1, std::vector<std::pair<double, double>> aw) {
    Signal s;
    s.c0 = c0;
    s.c1 = c1;
    for (const auto& [a, w] : aw) s.terms.push_back({a, w, ph(rng)});
    return s;
  };
  double target_speed = 0.0;
  // Room: x, y in [-3, 3], z in [0, 3]; the body stays in |x| < 1.9, |y| < 1.7, z in [0.9, 2.1].
  switch (kind) {
    case TrajectoryKind::kEasy:
      pos_[0] = S(0.0, 0.0, {{1.55, 0.50}, {0.25, 1.30}});
      pos_[1] = S(0.0, 0.0, {{1.35, 0.37}, {0.25, 1.10}});
      pos_[2] = S(1.45, 0.0, {{0.35, 0.60}, {0.10, 1.70}});
      yaw_ = S(ph(rng), 0.20, {{0.6, 0.30}});
      pitch_ = S(0.0, 0.0, {{0.08, 0.70}});
      roll_ = S(0.0, 0.0, {{0.08, 0.90}});
      target_speed = 0.7;
      break;
    case TrajectoryKind::kAggressive:
      pos_[0] = S(0.0, 0.0, {{1.45, 0.50}, {0.35, 1.90}});
      pos_[1] = S(0.0, 0.0, {{1.30, 0.43}, {0.30, 1.70}});
      pos_[2] = S(1.50, 0.0, {{0.40, 0.80}, {0.15, 2.30}});
      yaw_ = S(ph(rng), 0.4, {{1.0, 1.6}, {0.25, 3.1}});
      pitch_ = S(0.0, 0.0, {{0.25, 2.1}, {0.08, 3.7}});
      roll_ = S(0.0, 0.0, {{0.30, 2.6}, {0.08, 4.3}});
      target_speed = 2.0;
      break;
    case TrajectoryKind::kLoop: {
      // Three periods of a figure eight in warped time; tau runs to duration - static - blend/2.
      const double tau_end = duration_s - static_s - 0.5 * blend_s;
      const double w = 2.0 * kPi * 3.0 / tau_end;
      auto fixed = [](double c0, double c1, std::vector<Signal::Term> t) {
        Signal s;
        s.c0 = c0;
        s.c1 = c1;
        s.terms = std::move(t);
        return s;
      };
      pos_[0] = fixed(0.0, 0.0, {{1.7, w, 0.5 * kPi}});
      pos_[1] = fixed(0.0, 0.0, {{1.3, 2.0 * w, 0.0}});
      pos_[2] = fixed(1.45, 0.0, {{0.3, w, 0.0}});
      yaw_ = fixed(ph(rng), w, {{0.3, 2.0 * w, 0.0}});
      pitch_ = fixed(0.0, 0.0, {{0.05, 3.0 * w, 0.0}});
      roll_ = fixed(0.0, 0.0, {{0.05, 2.0 * w, 0.0}});
      break;
    }
  }
  if (target_speed > 0.0) {
    // Mean speed grows monotonically with the time scale of the position signals: bisect.
    double lo = 0.05, hi = 20.0;
    for (int it = 0; it < 50; ++it) {
      pos_scale_ = 0.5 * (lo + hi);
      (MeanSpeed() < target_speed ? lo : hi) = pos_scale_;
    }
    pos_scale_ = 0.5 * (lo + hi);
  }
}

void MotionModel::Warp(double t, double* tau, double* dtau, double* ddtau) const {
  if (t <= static_) {
    *tau = *dtau = *ddtau = 0.0;
    return;
  }
  if (blend_ <= 0.0 || t >= static_ + blend_) {
    *tau = t - static_ - 0.5 * blend_;
    *dtau = 1.0;
    *ddtau = 0.0;
    return;
  }
  // w(u) = 6u^5 - 15u^4 + 10u^3 (C2 smoothstep), tau = integral of w dt.
  const double u = (t - static_) / blend_;
  const double u2 = u * u, u3 = u2 * u, u4 = u3 * u;
  *tau = blend_ * (u4 * u2 - 3.0 * u4 * u + 2.5 * u4);
  *dtau = 6.0 * u4 * u - 15.0 * u4 + 10.0 * u3;
  *ddtau = (30.0 * u4 - 60.0 * u3 + 30.0 * u2) / blend_;
}

MotionState MotionModel::State(double t) const {
  double tau, dtau, ddtau;
  Warp(t, &tau, &dtau, &ddtau);
  MotionState st;
  st.t = t;
  // x(t) = S(k tau): x' = S' k tau', x'' = S'' k^2 tau'^2 + S' k tau''.
  Vec3 p, v, a;
  for (int i = 0; i < 3; ++i) {
    double f, df, ddf;
    pos_[i].Eval(pos_scale_ * tau, &f, &df, &ddf);
    p(i) = f;
    v(i) = df * pos_scale_ * dtau;
    a(i) = ddf * pos_scale_ * pos_scale_ * dtau * dtau + df * pos_scale_ * ddtau;
  }
  double yaw, dyaw, pitch, dpitch, roll, droll, unused;
  yaw_.Eval(tau, &yaw, &dyaw, &unused);
  pitch_.Eval(tau, &pitch, &dpitch, &unused);
  roll_.Eval(tau, &roll, &droll, &unused);
  dyaw *= dtau;
  dpitch *= dtau;
  droll *= dtau;
  const Mat3 Rxm = Rx(roll), Rym = Ry(pitch);
  const Mat3 R_W_F = Rz(yaw) * Rym * Rxm;
  // Body-frame rate of R = Rz Ry Rx: omega_F = droll e_x + Rx^T dpitch e_y + Rx^T Ry^T dyaw e_z.
  const Vec3 omega_F = Vec3(droll, 0, 0) + Rxm.transpose() * Vec3(0, dpitch, 0) +
                       Rxm.transpose() * Rym.transpose() * Vec3(0, 0, dyaw);
  const Mat3 RFB = R_F_B();
  st.T_W_B = SE3(Mat3(R_W_F * RFB), p);
  st.v_W = v;
  st.a_W = a;
  st.omega_B = RFB.transpose() * omega_F;
  return st;
}

double MotionModel::MeanSpeed() const {
  const int n = static_cast<int>(duration_ * 100.0);
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) sum += State(duration_ * i / n).v_W.norm();
  return sum / (n + 1);
}

double MotionModel::MaxAngularRate() const {
  const int n = static_cast<int>(duration_ * 100.0);
  double m = 0.0;
  for (int i = 0; i <= n; ++i) m = std::max(m, State(duration_ * i / n).omega_B.norm());
  return m;
}

}  // namespace dkvins::sim
