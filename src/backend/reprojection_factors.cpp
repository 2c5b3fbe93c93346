#include "backend/reprojection_factors.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "backend/parameter_blocks.h"
#include "core/error.h"
#include "core/lie.h"

namespace dkvins::backend {

std::string ReprojectionNoise::Check() const {
  if (!(std::isfinite(focal_px) && focal_px > 0))
    return fmt::format("reprojection noise: focal_px must be > 0 (got {})", focal_px);
  if (!(std::isfinite(sigma_px) && sigma_px > 0))
    return fmt::format("reprojection noise: sigma_px must be > 0 (got {})", sigma_px);
  return "";
}

double ReprojectionNoise::SqrtInformation() const {
  const std::string err = Check();
  if (!err.empty()) throw ConfigError(err);
  return focal_px / sigma_px;
}

namespace {

using Mat36 = Eigen::Matrix<double, 3, 6>;
using RowMat27 = Eigen::Matrix<double, 2, 7, Eigen::RowMajor>;

struct Rigid {
  Mat3 R;
  Vec3 t;
};

Rigid RigidFromBlockUncached(const double* p) {
  const SE3 T = PoseFromBlock(p);
  return {T.R(), T.t()};
}

// A window linearization evaluates ~1200 reprojections over ~14 pose blocks, and each needs the
// rotation matrices of 3-4 of them (a quaternion normalization and conversion each). A small
// per-thread table keyed by the block's address remembers the last conversion; an entry is used
// only when all 7 numbers are bit for bit the ones it was made from, so the result is exactly the
// uncached one, whatever the solver did to the block in between.
// The 7 doubles at a and b are the same bit for bit (memcmp's test, without its call).
inline bool SameBits(const double* a, const double* b) {
  uint64_t diff = 0;
  for (int k = 0; k < 7; ++k) {
    uint64_t x, y;
    std::memcpy(&x, a + k, sizeof(x));
    std::memcpy(&y, b + k, sizeof(y));
    diff |= x ^ y;
  }
  return diff == 0;
}

Rigid RigidFromBlock(const double* p) {  // a copy: two blocks may share a slot
  struct Entry {
    const double* at = nullptr;
    double x[7] = {};
    Rigid rigid;
  };
  constexpr size_t kSlots = 64;
  thread_local Entry table[kSlots];
  Entry& e = table[(reinterpret_cast<uintptr_t>(p) / sizeof(double)) % kSlots];
  if (e.at != p || !SameBits(e.x, p)) {
    e.at = p;
    std::memcpy(e.x, p, sizeof(e.x));
    e.rigid = RigidFromBlockUncached(p);
  }
  return e.rigid;
}

// Homogeneous transfer h = rho * p_Cc (see header) and its derivatives with respect to the
// tangent of every input: pose_i, pose_j, T_B_C0, T_B_Cc (d_t, d_phi each) and rho.
struct Transfer {
  Vec3 h;
  Mat36 d_pose_i, d_pose_j, d_ex0, d_exc;
  Vec3 d_rho;
  Mat3 d_u;  // d h / d (x_i, y_i, 1): moves of the anchor observation
};

// Which of Transfer's derivatives a caller reads (the others are left unset): a window with fixed
// extrinsics needs neither d_ex0 nor d_exc, and only the time-offset factors need d_u.
struct WantedDerivatives {
  bool poses = false;  // d_pose_i, d_pose_j, d_rho
  bool ex0 = false, exc = false, u = false;
  bool any() const { return poses || ex0 || exc || u; }
};

// M [v]x without forming [v]x: row k of the product is m_k^T [v]x = (m_k x v)^T.
Mat3 TimesHat(const Mat3& M, const Vec3& v) {
  Mat3 out;
  for (int k = 0; k < 3; ++k) out.row(k) = M.row(k).transpose().cross(v).transpose();
  return out;
}

// Written into *out_ptr (a Transfer is 87 doubles: returning it by value cost a copy per residual).
void ComputeTransfer(const Rigid& Ti, const Rigid& Tj, const Rigid& T0, const Rigid& Tc, double rho,
                     const Vec2& xy_i, const WantedDerivatives& want, Transfer* out_ptr) {
  Transfer& out = *out_ptr;
  const Vec3 u(xy_i.x(), xy_i.y(), 1.0);
  const Vec3 hBi = T0.R * u + rho * T0.t;
  const Vec3 hW = Ti.R * hBi + rho * Ti.t;
  const Vec3 hBj = Tj.R.transpose() * (hW - rho * Tj.t);
  out.h = Tc.R.transpose() * (hBj - rho * Tc.t);
  if (!want.any()) return;
  const Mat3 Rc_t = Tc.R.transpose();
  const Mat3 Rcj = Rc_t * Tj.R.transpose();  // world -> camera c of frame j (rotation)
  const Mat3 Rcji = Rcj * Ti.R;              // body i -> camera c of frame j
  // Right perturbation R Exp(d_phi): d(R v)/d_phi = -R [v]x; d(R^T v)/d_phi = [R^T v]x.
  if (want.poses) {
    out.d_pose_i.leftCols<3>() = rho * Rcj;
    out.d_pose_i.rightCols<3>() = -TimesHat(Rcji, hBi);
    out.d_pose_j.leftCols<3>() = -rho * Rcj;
    out.d_pose_j.rightCols<3>() = TimesHat(Rc_t, hBj);
    out.d_rho = Rc_t * (Tj.R.transpose() * (Ti.R * T0.t + Ti.t - Tj.t) - Tc.t);
  }
  if (want.ex0 || want.u) out.d_u = Rcji * T0.R;
  if (want.ex0) {
    out.d_ex0.leftCols<3>() = rho * Rcji;
    out.d_ex0.rightCols<3>() = -TimesHat(out.d_u, u);
  }
  if (want.exc) {
    out.d_exc.leftCols<3>() = -rho * Rc_t;
    out.d_exc.rightCols<3>() = Hat(out.h);
  }
}

// Residual from h; returns false (and a finite, clamped residual) for an invalid point.
// d_r_d_h is filled only for a valid point.
bool Project(const Vec3& h, double rho, const Vec2& xy_j, const Mat2& sqrt_info, double* residual, Mat23* d_r_d_h) {
  const double bound = kMinCosine * std::max(h.norm(), 1e-12);
  const bool valid = rho >= 0.0 && h.z() > bound && std::isfinite(h.z());
  const double z = std::isfinite(h.z()) ? std::max(h.z(), bound) : bound;
  Eigen::Map<Vec2> r(residual);
  if (std::isfinite(h.x()) && std::isfinite(h.y())) {
    r = sqrt_info * (Vec2(h.x() / z, h.y() / z) - xy_j);
  } else {
    r.setConstant(sqrt_info.cwiseAbs().maxCoeff() / kMinCosine);
  }
  if (valid && d_r_d_h) {
    const double iz = 1.0 / z;
    Mat23 d_xy_d_h;
    d_xy_d_h << iz, 0, -h.x() * iz * iz, 0, iz, -h.y() * iz * iz;
    *d_r_d_h = sqrt_info * d_xy_d_h;
  }
  return valid;
}

void FillPoseJacobian(double* jac, bool valid, const Mat23& d_r_d_h, const Mat36& d_h) {
  if (!jac) return;
  Eigen::Map<RowMat27> J(jac);
  J.setZero();
  if (valid) J.leftCols<6>() = d_r_d_h * d_h;
}

void FillRhoJacobian(double* jac, bool valid, const Mat23& d_r_d_h, const Vec3& d_h) {
  if (!jac) return;
  Eigen::Map<Vec2> J(jac);
  if (valid) {
    J = d_r_d_h * d_h;
  } else {
    J.setZero();
  }
}

bool AnyJacobian(double** jacobians, int n) {
  if (!jacobians) return false;
  for (int k = 0; k < n; ++k)
    if (jacobians[k]) return true;
  return false;
}

const Rigid kIdentity{Mat3::Identity(), Vec3::Zero()};


constexpr int NumBlocks(ProjectionLayout L) {
  return L == ProjectionLayout::kTwoFrameTwoCam ? 5 : L == ProjectionLayout::kTwoFrameOneCam ? 4 : 3;
}

struct LayoutEvaluation {
  Transfer tr;
  Mat23 d_r_d_h = Mat23::Zero();
  bool valid = false;
};

// Layout L's factor at the observations xy_i (anchor), xy_j: the residual and, when `want`, the
// Jacobians of the layout's own blocks (parameters[0 .. NumBlocks(L) - 1]).
LayoutEvaluation EvaluateLayout(ProjectionLayout L, double const* const* p, const Vec2& xy_i, const Vec2& xy_j,
                                const Mat2& sqrt_info, const WantedDerivatives& want, double* residuals,
                                double** jacobians) {
  LayoutEvaluation e;
  const double rho = p[NumBlocks(L) - 1][0];
  switch (L) {
    case ProjectionLayout::kTwoFrameOneCam: {
      const Rigid Tbc = RigidFromBlock(p[2]);
      ComputeTransfer(RigidFromBlock(p[0]), RigidFromBlock(p[1]), Tbc, Tbc, rho, xy_i, want, &e.tr);
      break;
    }
    case ProjectionLayout::kTwoFrameTwoCam:
      ComputeTransfer(RigidFromBlock(p[0]), RigidFromBlock(p[1]), RigidFromBlock(p[2]), RigidFromBlock(p[3]), rho,
                      xy_i, want, &e.tr);
      break;
    case ProjectionLayout::kOneFrameTwoCam:
      ComputeTransfer(kIdentity, kIdentity, RigidFromBlock(p[0]), RigidFromBlock(p[1]), rho, xy_i, want, &e.tr);
      break;
  }
  e.valid = Project(e.tr.h, rho, xy_j, sqrt_info, residuals, &e.d_r_d_h);
  if (!jacobians) return e;
  const Transfer& tr = e.tr;
  double** J = jacobians;
  switch (L) {
    case ProjectionLayout::kTwoFrameOneCam:
      FillPoseJacobian(J[0], e.valid, e.d_r_d_h, tr.d_pose_i);
      FillPoseJacobian(J[1], e.valid, e.d_r_d_h, tr.d_pose_j);
      FillPoseJacobian(J[2], e.valid, e.d_r_d_h, tr.d_ex0 + tr.d_exc);  // same extrinsic at both ends
      FillRhoJacobian(J[3], e.valid, e.d_r_d_h, tr.d_rho);
      break;
    case ProjectionLayout::kTwoFrameTwoCam:
      FillPoseJacobian(J[0], e.valid, e.d_r_d_h, tr.d_pose_i);
      FillPoseJacobian(J[1], e.valid, e.d_r_d_h, tr.d_pose_j);
      FillPoseJacobian(J[2], e.valid, e.d_r_d_h, tr.d_ex0);
      FillPoseJacobian(J[3], e.valid, e.d_r_d_h, tr.d_exc);
      FillRhoJacobian(J[4], e.valid, e.d_r_d_h, tr.d_rho);
      break;
    case ProjectionLayout::kOneFrameTwoCam:
      FillPoseJacobian(J[0], e.valid, e.d_r_d_h, tr.d_ex0);
      FillPoseJacobian(J[1], e.valid, e.d_r_d_h, tr.d_exc);
      FillRhoJacobian(J[2], e.valid, e.d_r_d_h, tr.d_rho);
      break;
  }
  return e;
}

// d r / d td (see the header), zero for an invalid point.
void FillTdJacobian(double* jac, bool valid, const Mat23& d_r_d_h, const Transfer& tr, const TimedObservation& i,
                    const TimedObservation& j, const Mat2& sqrt_info) {
  if (!jac) return;
  Eigen::Map<Vec2> J(jac);
  if (valid) {
    J = d_r_d_h * tr.d_u.leftCols<2>() * (-i.vel) + sqrt_info * j.vel;
  } else {
    J.setZero();
  }
}

// The derivatives layout L's requested Jacobians read (jacobians[k] null: block k is held).
WantedDerivatives WantedFor(ProjectionLayout L, double** J) {
  WantedDerivatives w;
  if (!J) return w;
  switch (L) {
    case ProjectionLayout::kTwoFrameOneCam:
      w.poses = J[0] || J[1] || J[3];
      w.ex0 = w.exc = J[2] != nullptr;
      break;
    case ProjectionLayout::kTwoFrameTwoCam:
      w.poses = J[0] || J[1] || J[4];
      w.ex0 = J[2] != nullptr;
      w.exc = J[3] != nullptr;
      break;
    case ProjectionLayout::kOneFrameTwoCam:
      w.poses = J[2] != nullptr;  // d_rho
      w.ex0 = J[0] != nullptr;
      w.exc = J[1] != nullptr;
      break;
  }
  return w;
}

}  // namespace

template <ProjectionLayout L>
bool ProjectionFactor<L>::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  double** J = AnyJacobian(jacobians, NumBlocks(L)) ? jacobians : nullptr;
  EvaluateLayout(L, parameters, xy_i_, xy_j_, sqrt_info_, WantedFor(L, J), residuals, J);
  return true;
}

template <ProjectionLayout L>
bool ProjectionTdFactor<L>::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  constexpr int n = NumBlocks(L);  // td is block n
  const double td = parameters[n][0];
  double** J = AnyJacobian(jacobians, n + 1) ? jacobians : nullptr;
  WantedDerivatives want = WantedFor(L, J);
  want.u = J && J[n];
  const LayoutEvaluation e = EvaluateLayout(L, parameters, i_.At(td), j_.At(td), sqrt_info_, want, residuals, J);
  if (J) FillTdJacobian(J[n], e.valid, e.d_r_d_h, e.tr, i_, j_, sqrt_info_);
  return true;
}

template class ProjectionFactor<ProjectionLayout::kTwoFrameOneCam>;
template class ProjectionFactor<ProjectionLayout::kTwoFrameTwoCam>;
template class ProjectionFactor<ProjectionLayout::kOneFrameTwoCam>;
template class ProjectionTdFactor<ProjectionLayout::kTwoFrameOneCam>;
template class ProjectionTdFactor<ProjectionLayout::kTwoFrameTwoCam>;
template class ProjectionTdFactor<ProjectionLayout::kOneFrameTwoCam>;

double FeatureDepthInTarget(const double* pose_i, const double* pose_j, const double* T_B_C0, const double* T_B_Cc,
                            double inv_depth, const Vec2& xy_i) {
  Transfer tr;
  ComputeTransfer(RigidFromBlockUncached(pose_i), RigidFromBlockUncached(pose_j), RigidFromBlockUncached(T_B_C0),
                  RigidFromBlockUncached(T_B_Cc), inv_depth, xy_i, WantedDerivatives{}, &tr);
  if (inv_depth == 0.0)
    return tr.h.z() >= 0 ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
  return tr.h.z() / inv_depth;
}

}  // namespace dkvins::backend
