// Visual reprojection factors on inverse depth (parameter layout: backend/parameter_blocks.h).
//
// A feature is anchored in the left camera C0 of frame i with normalized coordinates
// xy_i and inverse depth rho: p_Ci = (x_i, y_i, 1) / rho. It is transferred to the observing
// camera c of frame j,
//     p_Cj = T_B_Cc^-1 * T_W_Bj^-1 * T_W_Bi * T_B_C0 * p_Ci,
// and the residual lives in the normalized image plane of that camera:
//     r = W * (p_Cj.xy / p_Cj.z - xy_j),
// W the 2x2 square-root information of the observation xy_j (backend/observation_whitening.h):
// (focal_px / sigma_px) I for pinhole lenses, J_uv_xy(xy_j) / sigma_px for fisheye lenses, whose
// pixels per normalized unit fall off as cos^2 of the ray angle. Either way W whitens the residual
// to "pixels over sigma" (to first order).
//
// Why the normalized plane (not the unit-sphere tangent plane): the front end hands over
// undistorted normalized coordinates (rays within frontend.max_ray_angle_deg < 90 deg), and with
// W from the lens the normalized residual weighs every observation by its pixel noise; a bearing
// residual would be needed only for rays at >= 90 deg.
//
// The transfer is computed in homogeneous inverse-depth form (Civera et al., "Inverse
// Depth Parametrization for Monocular SLAM", T-RO 2008): h = rho * p_Cj
//     h = R_CjCi * (x_i, y_i, 1) + rho * t_CjCi,
// which has the same projection as p_Cj for rho > 0 and stays finite at rho = 0 (a point
// at infinity). A point is valid when rho >= 0 and h lies in front of the observing camera
// (h.z > kMinCosine * |h|). For an invalid point the factor returns a finite residual computed
// with h.z clamped to that bound and zero Jacobians, so a solver step that pushes a point
// behind a camera raises the cost and gets rejected, and nothing ever turns into NaN.
//
// Jacobians: 7-column pose / extrinsic Jacobians hold d r / d(d_t, d_phi) in their first
// six columns (tangent of PoseManifold) and a zero 7th column.
#pragma once
#include <string>

#include <ceres/sized_cost_function.h>

#include "core/types.h"

namespace dkvins::backend {

// Image-noise model for the reprojection factors.
struct ReprojectionNoise {
  double focal_px = 460.0;  // focal length the normalized residual is scaled by
  double sigma_px = 1.5;    // feature position standard deviation in pixels
  std::string Check() const;  // "" when valid, else a readable reason
  // focal_px / sigma_px; throws ConfigError when Check() fails.
  double SqrtInformation() const;
};

// Cosine bound of the "in front of the camera" test (about 89.94 deg off the optical axis).
constexpr double kMinCosine = 1e-3;

// Parameter layouts of the factors (the blocks they take, in order):
//   kTwoFrameOneCam  feature anchored in frame i's left camera, observed in frame j's left camera:
//                    pose_i (7), pose_j (7), T_B_C0 (7), inv_depth (1).
//   kTwoFrameTwoCam  ... observed in frame j's right camera: pose_i, pose_j, T_B_C0, T_B_C1 (7), inv_depth.
//   kOneFrameTwoCam  ... observed in the right camera of the same frame (the body pose cancels):
//                    T_B_C0, T_B_C1, inv_depth.
enum class ProjectionLayout { kTwoFrameOneCam, kTwoFrameTwoCam, kOneFrameTwoCam };

namespace internal {
// The Ceres base of a layout, with kExtra more blocks at the end (the td factors: td, 1 double).
template <ProjectionLayout L, int... kExtra>
struct ProjectionCost;
template <int... kExtra>
struct ProjectionCost<ProjectionLayout::kTwoFrameOneCam, kExtra...> {
  using type = ceres::SizedCostFunction<2, 7, 7, 7, 1, kExtra...>;
};
template <int... kExtra>
struct ProjectionCost<ProjectionLayout::kTwoFrameTwoCam, kExtra...> {
  using type = ceres::SizedCostFunction<2, 7, 7, 7, 7, 1, kExtra...>;
};
template <int... kExtra>
struct ProjectionCost<ProjectionLayout::kOneFrameTwoCam, kExtra...> {
  using type = ceres::SizedCostFunction<2, 7, 7, 1, kExtra...>;
};
}  // namespace internal

// The reprojection factor of layout L with fixed observations xy_i (anchor), xy_j.
template <ProjectionLayout L>
class ProjectionFactor : public internal::ProjectionCost<L>::type {
 public:
  // sqrt_info: W of the observation xy_j (see the top of this file); a scalar s means s * I.
  ProjectionFactor(const Vec2& xy_i, const Vec2& xy_j, const Mat2& sqrt_info)
      : xy_i_(xy_i), xy_j_(xy_j), sqrt_info_(sqrt_info) {}
  ProjectionFactor(const Vec2& xy_i, const Vec2& xy_j, double sqrt_info)
      : ProjectionFactor(xy_i, xy_j, Mat2(sqrt_info * Mat2::Identity())) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec2 xy_i_, xy_j_;
  Mat2 sqrt_info_;
};

using ProjectionTwoFrameOneCamFactor = ProjectionFactor<ProjectionLayout::kTwoFrameOneCam>;
using ProjectionTwoFrameTwoCamFactor = ProjectionFactor<ProjectionLayout::kTwoFrameTwoCam>;
using ProjectionOneFrameTwoCamFactor = ProjectionFactor<ProjectionLayout::kOneFrameTwoCam>;

// The camera-IMU time offset td (t_imu = t_cam + td) enters through the observations (Qin & Shen
// 2018, "Online temporal calibration for monocular visual-inertial systems", Sec. IV): a frame's
// state sits at IMU time t_cam + td_frame (td_frame: the estimate when the frame was added) while
// the image was taken at t_cam + td, so to first order the feature at the state's time is at
//     xy(td) = xy + (td_frame - td) * vel     (vel: image-plane velocity, normalized units / s).
// A rolling shutter exposes the feature's row dt_row later than the stamp (dt_row = (v - v_c) *
// line_delay, CameraCalibration::RowTimeOffsetS), at t_cam + td + dt_row. The observation is first
// moved back over dt_row by row_shift, then by td as above:
//     xy(td) = xy + row_shift + (td_frame - td) * vel,   row_shift ~ -dt_row * vel,
// per observation, so td and the line delay compose and d xy / d td is still -vel. row_shift is a
// constant of the solve: the estimator predicts it from the state (Estimator::RowShift), to second
// order in dt_row where -dt_row * vel would leave ~0.1 px at 3 rad/s over half a 14 ms readout.
struct TimedObservation {
  Vec2 xy = Vec2::Zero();
  Vec2 vel = Vec2::Zero();
  double td_frame = 0.0;            // s
  Vec2 row_shift = Vec2::Zero();    // normalized units: from the row's exposure to the stamp (0: global shutter)
  Vec2 At(double td) const { return xy + row_shift + (td_frame - td) * vel; }
};

// The three factors above with td (1 double, seconds) as an extra last parameter block; both
// ends of the factor move with td. Jacobian wrt td:
//     d r / d td = d r/d xy_i * (-vel_i) + W * vel_j.
template <ProjectionLayout L>
class ProjectionTdFactor : public internal::ProjectionCost<L, 1>::type {
 public:
  ProjectionTdFactor(const TimedObservation& i, const TimedObservation& j, const Mat2& sqrt_info)
      : i_(i), j_(j), sqrt_info_(sqrt_info) {}
  ProjectionTdFactor(const TimedObservation& i, const TimedObservation& j, double sqrt_info)
      : ProjectionTdFactor(i, j, Mat2(sqrt_info * Mat2::Identity())) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  TimedObservation i_, j_;
  Mat2 sqrt_info_;
};

using ProjectionTwoFrameOneCamTdFactor = ProjectionTdFactor<ProjectionLayout::kTwoFrameOneCam>;
using ProjectionTwoFrameTwoCamTdFactor = ProjectionTdFactor<ProjectionLayout::kTwoFrameTwoCam>;
using ProjectionOneFrameTwoCamTdFactor = ProjectionTdFactor<ProjectionLayout::kOneFrameTwoCam>;

// Instantiated once, in reprojection_factors.cpp.
extern template class ProjectionFactor<ProjectionLayout::kTwoFrameOneCam>;
extern template class ProjectionFactor<ProjectionLayout::kTwoFrameTwoCam>;
extern template class ProjectionFactor<ProjectionLayout::kOneFrameTwoCam>;
extern template class ProjectionTdFactor<ProjectionLayout::kTwoFrameOneCam>;
extern template class ProjectionTdFactor<ProjectionLayout::kTwoFrameTwoCam>;
extern template class ProjectionTdFactor<ProjectionLayout::kOneFrameTwoCam>;

// Depth of the anchored feature in the observing camera (p_Cj.z); +-inf for rho == 0 (sign of
// the viewing direction), <= 0 when behind the camera. Poses as 7-blocks; pass the
// same pointer twice for pose_i == pose_j or T_B_C0 == T_B_C1. For outlier rejection.
double FeatureDepthInTarget(const double* pose_i, const double* pose_j, const double* T_B_C0,
                            const double* T_B_Cc, double inv_depth, const Vec2& xy_i);

}  // namespace dkvins::backend
