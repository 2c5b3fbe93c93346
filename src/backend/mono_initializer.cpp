#include "backend/mono_initializer.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Dense>

#include "core/error.h"

namespace dkvins::backend {

std::string MonoInitOptions::Check() const {
  const std::string s = sfm.Check();
  if (!s.empty()) return s;
  if (!(gravity_norm > 0)) return "gravity_norm must be > 0";
  if (!(max_gravity_norm_error > 0)) return "max_gravity_norm_error must be > 0";
  if (gravity_refine_iterations < 0) return "gravity_refine_iterations must be >= 0";
  if (!(min_scale > 0)) return "min_scale must be > 0";
  if (!(max_alignment_rms > 0)) return "max_alignment_rms must be > 0";
  if (!(max_gyro_bias > 0)) return "max_gyro_bias must be > 0";
  if (!(max_interval_s > 0)) return "max_interval_s must be > 0";
  if (!(accel_bias_prior_sigma > 0) || !(alignment_row_sigma > 0)) return "accel_bias_prior_sigma and alignment_row_sigma must be > 0";
  return "";
}

namespace {

std::string Num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// Inputs of the alignment: body rotations and camera positions (SfM, c0 frame) per frame.
struct AlignmentInput {
  std::vector<Mat3> R_c0_B;
  std::vector<Vec3> pbar_c0_C;  // up to scale
  Vec3 p_B_C = Vec3::Zero();
  std::vector<std::shared_ptr<imu::Preintegration>> pre;
};

// (a) Gyroscope bias by linear least squares around the current bias (Qin 2018, eq. 15).
Vec3 SolveGyroBias(const AlignmentInput& in, const Vec3& bg) {
  Mat3 H = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  for (size_t k = 1; k < in.pre.size(); ++k) {
    const auto& p = *in.pre[k];
    const Mat3 q_ij = in.R_c0_B[k - 1].transpose() * in.R_c0_B[k];
    const Quat dq = p.Corrected(bg, p.ba_lin()).dq;
    const Vec3 r = so3::Log(Mat3(dq.toRotationMatrix().transpose() * q_ij));
    const Mat3 J = p.J_R_bg();
    H += J.transpose() * J;
    b += J.transpose() * r;
  }
  return bg + H.ldlt().solve(b);
}

// Builds the rows of (b) for unknowns [v_B0 .. v_B(n-1) (3n), gravity terms (gcols), s (1)].
// With gravity_basis (3 x gcols) and g0: g = g0 + gravity_basis * w.
// ba_weight > 0 appends the accelerometer bias (3 columns after s, first order through
// J_p_ba, J_v_ba) with the prior rows ba_weight * ba = 0.
void BuildAlignment(const AlignmentInput& in, const Eigen::MatrixXd& gravity_basis, const Vec3& g0,
                    double ba_weight, Eigen::MatrixXd* A, Eigen::VectorXd* b) {
  const int n = static_cast<int>(in.R_c0_B.size());
  const int gcols = static_cast<int>(gravity_basis.cols());
  const bool with_ba = ba_weight > 0;
  const int cols = 3 * n + gcols + 1 + (with_ba ? 3 : 0);
  const int gi = 3 * n, si = 3 * n + gcols, bi = si + 1;
  const int rows = 6 * (n - 1) + (with_ba ? 3 : 0);
  A->setZero(rows, cols);
  b->setZero(rows);
  if (with_ba) A->block<3, 3>(6 * (n - 1), bi) = ba_weight * Mat3::Identity();
  for (int k = 1; k < n; ++k) {
    const int i = k - 1, r = 6 * i;
    const auto& p = *in.pre[k];
    const double T = p.dt();
    const Mat3 Ri_t = in.R_c0_B[i].transpose();
    const Mat3 Rij = Ri_t * in.R_c0_B[k];
    const Mat3 Ag_p = -0.5 * T * T * Ri_t, Ag_v = -T * Ri_t;
    // Position rows.
    A->block<3, 3>(r, 3 * i) = -T * Mat3::Identity();
    A->block(r, gi, 3, gcols) = Ag_p * gravity_basis;
    A->block<3, 1>(r, si) = Ri_t * (in.pbar_c0_C[k] - in.pbar_c0_C[i]);
    b->segment<3>(r) = p.delta_p() + Rij * in.p_B_C - in.p_B_C - Ag_p * g0;
    // Velocity rows.
    A->block<3, 3>(r + 3, 3 * i) = -Mat3::Identity();
    A->block<3, 3>(r + 3, 3 * k) = Rij;
    A->block(r + 3, gi, 3, gcols) = Ag_v * gravity_basis;
    b->segment<3>(r + 3) = p.delta_v() - Ag_v * g0;
    if (with_ba) {  // dp(ba) ~= dp + J_p_ba (ba - ba_lin), the same for dv
      A->block<3, 3>(r, bi) = -p.J_p_ba();
      A->block<3, 3>(r + 3, bi) = -p.J_v_ba();
      b->segment<3>(r) -= p.J_p_ba() * p.ba_lin();
      b->segment<3>(r + 3) -= p.J_v_ba() * p.ba_lin();
    }
  }
}

Eigen::VectorXd Solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, double* rms) {
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  if (rms) *rms = std::sqrt((A * x - b).squaredNorm() / std::max<Eigen::Index>(1, b.size()));
  return x;
}

// Two unit vectors spanning the tangent plane of the sphere at the unit vector g.
Eigen::Matrix<double, 3, 2> TangentBasis(const Vec3& g) {
  const Vec3 a = std::abs(g.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 b1 = (a - g * g.dot(a)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = b1;
  B.col(1) = g.cross(b1);
  return B;
}

}  // namespace

MonoInitResult InitializeMonoInertial(const std::vector<FrameObservations>& frames,
                                      const std::vector<std::shared_ptr<imu::Preintegration>>& preintegrations,
                                      const SE3& T_B_C, const MonoInitOptions& o) {
  const std::string err = o.Check();
  if (!err.empty()) throw ConfigError("mono initializer options: " + err);
  MonoInitResult res;
  const int n = static_cast<int>(frames.size());
  if (n < 4) {
    res.reason = "mono initialization needs at least 4 frames, got " + std::to_string(n);
    return res;
  }
  if (static_cast<int>(preintegrations.size()) != n) {
    res.reason = "got " + std::to_string(preintegrations.size()) + " preintegrations for " + std::to_string(n) +
                 " frames (need one per frame, index 0 unused)";
    return res;
  }
  for (int k = 1; k < n; ++k) {
    const auto& p = preintegrations[k];
    if (!p || !(p->dt() > 0)) {
      res.reason = "no IMU preintegration between frames " + std::to_string(k - 1) + " and " + std::to_string(k);
      return res;
    }
    if (p->dt() > o.max_interval_s) {
      res.reason = "IMU interval " + std::to_string(k) + " is " + Num(p->dt()) + " s long (> " + Num(o.max_interval_s) + " s)";
      return res;
    }
  }

  // Vision-only structure from motion.
  const SfmResult sfm = SolveVisualSfm(frames, o.sfm);
  if (!sfm.ok) {
    res.sfm = sfm;
    res.reason = "visual SfM: " + sfm.reason;
    return res;
  }
  return AlignVisualInertial(sfm, preintegrations, T_B_C, o);
}

namespace {

// Gyroscope bias, twice: the second pass linearizes at the terms re-integrated with the first.
// in->pre ends re-integrated at *bg. False (with *why) for an implausible bias.
bool EstimateGyroBias(const std::vector<std::shared_ptr<imu::Preintegration>>& preintegrations, const MonoInitOptions& o,
                      AlignmentInput* in, Vec3* bg, std::string* why) {
  const int n = static_cast<int>(preintegrations.size());
  *bg = preintegrations[1]->bg_lin();
  for (int pass = 0; pass < 2; ++pass) {
    *bg = SolveGyroBias(*in, *bg);
    if (!bg->allFinite() || bg->norm() > o.max_gyro_bias) {
      *why = "implausible gyroscope bias " + Num(bg->norm()) + " rad/s (> " + Num(o.max_gyro_bias) + ")";
      return false;
    }
    for (int k = 1; k < n; ++k) {
      auto fresh = std::make_shared<imu::Preintegration>(*preintegrations[k]);
      fresh->Repropagate(*bg, preintegrations[k]->ba_lin());
      in->pre[k] = fresh;
    }
  }
  return true;
}

// The aligned states and points in the world frame: gravity along -z, yaw of the first body
// frame 0, first body at the origin. x: the final alignment's unknowns (velocities first).
void ExpressInWorldFrame(const AlignmentInput& in, const Vec3& g_hat, double s, const Eigen::VectorXd& x, const Vec3& bg,
                         const Vec3& ba, MonoInitResult* res) {
  const int n = static_cast<int>(in.R_c0_B.size());
  Mat3 R_W_c0 = Quat::FromTwoVectors(g_hat, -Vec3::UnitZ()).toRotationMatrix();
  const Mat3 R0 = R_W_c0 * in.R_c0_B[0];
  R_W_c0 = Eigen::AngleAxisd(-std::atan2(R0(1, 0), R0(0, 0)), Vec3::UnitZ()).toRotationMatrix() * R_W_c0;
  auto p_c0_B = [&](int k) { return Vec3(s * in.pbar_c0_C[k] - in.R_c0_B[k] * in.p_B_C); };
  const Vec3 origin = p_c0_B(0);
  for (int k = 0; k < n; ++k) {
    imu::NavState st;
    st.T_W_B = SE3(Mat3(R_W_c0 * in.R_c0_B[k]), Vec3(R_W_c0 * (p_c0_B(k) - origin)));
    st.v_W = R_W_c0 * in.R_c0_B[k] * x.segment<3>(3 * k);
    st.bg = bg;
    st.ba = ba;
    res->states.push_back(st);
  }
  for (const auto& [id, p] : res->sfm.points_c0) res->points_W[id] = R_W_c0 * (s * p - origin);
}

// (b) The linear system in velocities, gravity and scale (VINS-Mono sec. V-B, see the header): the
// direction of gravity, or false with res->reason when the solution is singular or implausible.
bool LinearAlignment(const AlignmentInput& in, const MonoInitOptions& o, Vec3* g_hat, MonoInitResult* res) {
  const int n = static_cast<int>(in.R_c0_B.size());
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  BuildAlignment(in, Mat3::Identity(), Vec3::Zero(), 0.0, &A, &b);
  double rms = 0.0;
  const Eigen::VectorXd x = Solve(A, b, &rms);
  const Vec3 g = x.segment<3>(3 * n);
  const double s = x(3 * n + 3);
  res->gravity_norm_linear = g.norm();
  if (!x.allFinite()) {
    res->reason = "linear alignment is singular";
    return false;
  }
  if (!(s > o.min_scale)) {
    res->reason = "linear alignment gave scale " + Num(s) + " (<= " + Num(o.min_scale) + ")";
    return false;
  }
  if (std::abs(g.norm() - o.gravity_norm) > o.max_gravity_norm_error) {
    res->reason = "linear alignment gave |g| = " + Num(g.norm()) + " m/s^2 (expected " + Num(o.gravity_norm) +
                  " +- " + Num(o.max_gravity_norm_error) + ")";
    return false;
  }
  *g_hat = g.normalized();
  return true;
}

// (c) Gravity refined on the sphere of radius |g| in its 2-D tangent plane (and optionally the
// accelerometer bias, as in VI ORB-SLAM).
bool RefineGravityOnSphere(const AlignmentInput& in, const MonoInitOptions& o, double ba_weight, Vec3* g_hat,
                           std::string* reason) {
  const int n = static_cast<int>(in.R_c0_B.size());
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  for (int it = 0; it < o.gravity_refine_iterations; ++it) {
    const Eigen::Matrix<double, 3, 2> B = TangentBasis(*g_hat);
    BuildAlignment(in, B, o.gravity_norm * *g_hat, ba_weight, &A, &b);
    const Eigen::VectorXd x = Solve(A, b, nullptr);
    if (!x.allFinite()) {
      *reason = "gravity refinement is singular";
      return false;
    }
    *g_hat = (o.gravity_norm * *g_hat + B * x.segment<2>(3 * n)).normalized();
  }
  return true;
}

}  // namespace

MonoInitResult AlignVisualInertial(const SfmResult& sfm,
                                   const std::vector<std::shared_ptr<imu::Preintegration>>& preintegrations,
                                   const SE3& T_B_C, const MonoInitOptions& o) {
  const std::string err = o.Check();
  if (!err.empty()) throw ConfigError("mono initializer options: " + err);
  MonoInitResult res;
  res.sfm = sfm;
  const int n = static_cast<int>(sfm.T_c0_C.size());
  if (!sfm.ok || n < 4 || static_cast<int>(preintegrations.size()) != n) {
    res.reason = "alignment needs a successful SfM of >= 4 frames and one preintegration per frame";
    return res;
  }
  for (int k = 1; k < n; ++k)
    if (!preintegrations[k] || !(preintegrations[k]->dt() > 0)) {
      res.reason = "no IMU preintegration between frames " + std::to_string(k - 1) + " and " + std::to_string(k);
      return res;
    }
  AlignmentInput in;
  const Mat3 R_C_B = T_B_C.R().transpose();
  in.p_B_C = T_B_C.t();
  for (int k = 0; k < n; ++k) {
    in.R_c0_B.push_back(res.sfm.T_c0_C[k].R() * R_C_B);
    in.pbar_c0_C.push_back(res.sfm.T_c0_C[k].t());
  }

  // (a) Gyroscope bias.
  in.pre = preintegrations;
  Vec3 bg;
  if (!EstimateGyroBias(preintegrations, o, &in, &bg, &res.reason)) return res;
  res.gyro_bias = bg;

  // (b) Velocities, gravity and scale; (c) gravity refined on the sphere.
  Vec3 g_hat;
  if (!LinearAlignment(in, o, &g_hat, &res)) return res;
  const double ba_weight = o.estimate_accel_bias ? o.alignment_row_sigma / o.accel_bias_prior_sigma : 0.0;
  if (!RefineGravityOnSphere(in, o, ba_weight, &g_hat, &res.reason)) return res;
  // Final velocities and scale with gravity fixed on the sphere.
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  BuildAlignment(in, Eigen::MatrixXd(3, 0), o.gravity_norm * g_hat, ba_weight, &A, &b);
  double rms = 0.0;
  const Eigen::VectorXd x = Solve(A, b, &rms);
  const double s = x(3 * n);
  const Vec3 g = o.gravity_norm * g_hat;
  const Vec3 ba = o.estimate_accel_bias ? Vec3(x.segment<3>(3 * n + 1)) : Vec3::Zero();
  res.accel_bias = ba;
  res.gravity_c0 = g;
  res.alignment_rms = rms;
  res.scale = s;
  if (!x.allFinite() || !(s > o.min_scale)) {
    res.reason = "refined alignment gave scale " + Num(s) + " (<= " + Num(o.min_scale) + ")";
    return res;
  }
  if (rms > o.max_alignment_rms) {
    res.reason = "alignment residual RMS " + Num(rms) + " > " + Num(o.max_alignment_rms);
    return res;
  }

  ExpressInWorldFrame(in, g_hat, s, x, bg, ba, &res);
  if (o.estimate_accel_bias)  // hand back terms linearized at the estimated biases
    for (int k = 1; k < n; ++k) {
      auto fresh = std::make_shared<imu::Preintegration>(*preintegrations[k]);
      fresh->Repropagate(bg, ba);
      in.pre[k] = fresh;
    }
  res.preintegrations = in.pre;
  res.ok = true;
  return res;
}

int ApplyInitialDepths(const MonoInitResult& result, const SE3& T_B_C, const std::vector<FrameKey>& window,
                       FeatureManager* features, double min_depth, double max_depth) {
  if (!result.ok || !features) return 0;
  int set = 0;
  for (auto& [id, t] : features->tracks()) {
    auto it = result.points_W.find(id);
    if (it == result.points_W.end() || t.obs.empty()) continue;
    const auto at = std::find(window.begin(), window.end(), t.anchor_key());
    const size_t a = static_cast<size_t>(at - window.begin());
    if (at == window.end() || a >= result.states.size()) continue;
    const SE3 T_W_C = result.states[a].T_W_B * T_B_C;
    const double z = (T_W_C.Inverse() * it->second).z();
    if (!(z > min_depth && z < max_depth)) continue;
    t.inv_depth = 1.0 / z;
    ++set;
  }
  return set;
}

}  // namespace dkvins::backend
