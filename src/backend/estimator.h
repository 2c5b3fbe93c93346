// Sliding-window visual-inertial estimator (VINS-Fusion class, written from the math):
// keyframe window with IMU preintegration factors, inverse-depth reprojection factors,
// a marginalization prior, keyframe selection by parallax, initialization, outlier
// rejection and failure detection with automatic re-initialization.
//
// It consumes FeatureFrames (tracked observations with stable ids) and raw IMU samples; it
// never knows which tracker produced the observations.
#pragma once
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include "backend/estimator_options.h"
#include "backend/feature_manager.h"
#include "backend/marginalization.h"
#include "backend/observation_whitening.h"
#include "backend/online_calibration.h"
#include "core/pose_manifold.h"
#include "backend/residual_term.h"
#include "backend/window_solver.h"
#include "backend/vio_estimator.h"
#include "backend/window_slots.h"
#include "camera/camera.h"
#include "core/feature_frame.h"
#include "core/measurements.h"
#include "core/trajectory.h"
#include "imu/nav_state.h"
#include "imu/preintegration.h"

namespace dkvins::backend {

struct EstimatorStats {
  int frames = 0;
  int keyframes = 0;
  int resets = 0;
  int initializations = 0;
  std::string init_method;            // how the last initialization was done
  std::vector<std::string> reset_reasons;
  std::vector<double> preintegration_ms, optimization_ms, marginalization_ms;
  std::vector<double> state_covariance_ms;  // state.csv only (sliding window: inside optimization_ms)
  int ceres_iterations = 0;
  int static_frames = 0;
  int dynamic_init_attempts = 0;
  std::string last_init_failure;              // frames detected as stationary (zero-velocity factor)
  CalibrationStats calibration;               // online time offset and extrinsics
};

// Where the estimator is in its life cycle (see ProcessFrame).
enum class InitState {
  kWaiting,        // keeps only the newest frame until the start can be initialized (at rest, moving, restart)
  kCollectingSfm,  // mono+IMU moving start: collecting a window of keyframes for structure from motion
  kTracking,       // initialized: every frame is solved in the sliding window
};

class Estimator : public VioEstimator {
 public:
  // cameras[0] is the left camera; cameras[1] (right) is needed in stereo modes.
  Estimator(const EstimatorOptions& options, const std::vector<CameraCalibration>& cameras,
            const ImuNoise& imu_noise);

  // imu: raw samples up to the frame's time (any overlap with earlier calls is ignored).
  void ProcessFrame(const FeatureFrame& frame, const ImuSamples& imu) override;

  bool initialized() const { return state_ == InitState::kTracking; }
  InitState init_state() const { return state_; }
  // Latest estimate of the newest frame; nullopt before initialization.
  std::optional<StampedPose> LatestPose() const override;
  std::optional<imu::NavState> LatestState() const override;
  // Keyframes whose poses became final (left the window) since the last call.
  std::vector<StampedPose> TakeFinishedKeyframes() override;
  // Keyframes still in the window (for flushing at the end of a run).
  std::vector<StampedPose> WindowKeyframes() const override;
  const EstimatorStats& stats() const override { return stats_; }
  Timestamp ImuClockStamp(Timestamp t_cam) const override;
  double time_offset_s() const { return td_[0]; }
  const EstimatorOptions& options() const { return options_; }

  // Keyframe data for loop closure (off by default: no cost, no behaviour change).
  void EnableKeyframeData(bool on) override { keyframe_data_ = on; }
  // Keyframes that left the window since the last call, with their features.
  std::vector<KeyframeData> TakeFinishedKeyframeData() override;
  // Frames still in the window (the same frames as WindowKeyframes), for flushing at the end.
  std::vector<KeyframeData> WindowKeyframeData() const override;
  // Covariance of the newest frame (state_covariance.h), computed after each solve while on.
  void EnableStateCovariance(bool on) override { state_covariance_ = on; }
  std::optional<Mat15> LatestStateCovariance() const override;

 private:
  struct FrameState {
    FrameKey key = 0;     // what the feature tracks' observations name the frame by (never renumbered)
    Timestamp t = 0;      // camera time: the frame's key in frame_features_ and the front-end
    Timestamp t_imu = 0;  // IMU-clock time of the state: t + td_frame; its IMU intervals end here
    double td_frame = 0;  // time offset (s) when the frame was added (reprojection_factors.h)
    Timestamp imu_end = 0;  // newest IMU sample when `pre` was made: pre holds its last sample after it
    double pose[7] = {0, 0, 0, 0, 0, 0, 1};
    double sb[9] = {0};
    std::shared_ptr<imu::Preintegration> pre;  // previous frame -> this frame
    bool is_static = false;
  };
  using Residual = ResidualTerm;

  // Fixed bounds, with their units (not tuning options).
  // Median parallax between two frames is trusted from this many shared features.
  static constexpr int kMinFeaturesForParallax = 10;
  // Preintegrated intervals longer than this (s; frames merged while at rest) are left out: the
  // first-order bias correction and the noise model no longer hold over such spans.
  static constexpr double kMaxImuFactorSpanS = 10.0;
  // |td| beyond this (s) is a failed estimate, not a clock offset.
  static constexpr double kMaxTimeOffsetS = 1.0;
  // Mono+IMU dynamic initialization needs the window to span at least this long (s).
  static constexpr double kMonoInitMinSpanS = 1.0;

  // Steps of ProcessFrame, in order.
  bool ImuGapForcesReset(Timestamp t);
  int AddToWindow(const FeatureFrame& frame);  // returns features tracked into the frame
  void DecideKeyframe(int tracked);           // sets marginalize_old_
  bool StepInitialization();                  // false: not initialized yet (window handled)
  void SolveAndSlide();

  void BufferImu(const ImuSamples& imu);
  std::shared_ptr<imu::Preintegration> Preintegrate(Timestamp t0, Timestamp t1, const FrameState& from);
  double ImuGapS(Timestamp t0, Timestamp t1) const;  // longest IMU-less stretch up to t1 (s)
  void PredictNewest();
  bool TryInitialize();
  bool TryInitializeMonoDynamic();
  CameraPoses CurrentCameraPoses() const;
  int WindowIndex(FrameKey key) const;  // the window position of the frame `key` (throws if none)
  void BuildResiduals(std::vector<Residual>* out);
  void Optimize();
  std::vector<SolverState> WindowStates();            // also decides which calibration blocks are free
  int SolveWithCeres(const std::vector<SolverState>& states);  // returns Ceres' iterations
  void RemoveOutliers();
  std::string DetectFailure();
  int FeaturesObservedIn(int frame) const;
  // newest_good: window index of the newest frame that passed the checks (restart point).
  void Reset(const std::string& reason, int newest_good);
  void SlideWindow(bool marginalize_old);
  void MarginalizeOldest();
  // r, or r with the old prior's td information faded (td_prior_fade), for the next prior.
  std::shared_ptr<const ceres::CostFunction> FadedTimeOffset(const Residual& r) const;
  void MarginalizeSecondNewest();
  // Makes `prior` the window's prior after a slide (its blocks kept their addresses).
  void AdoptPrior(std::shared_ptr<MarginalizationPrior> prior);
  void RefinePoseByPnP(int frame);
  imu::NavState StateOf(int i) const;
  void SetState(int i, const imu::NavState& s);

  EstimatorOptions options_;
  std::vector<CameraCalibration> cameras_;
  ImuNoise imu_noise_;
  ObservationWhitening whitening_;  // W of every observation's residual
  PoseManifold pose_manifold_;
  double ext_[2][7];
  // Online calibration (online_calibration.h). td_[0]: camera-IMU time offset in s.
  double td_[1] = {0.0};
  bool td_in_factors_ = false;  // observations follow td (estimated, or a non-zero fixed td_s)
  bool rolling_shutter_ = false;  // a camera in use has a line delay: observations follow their row's time
  bool ObservationsMove() const { return td_in_factors_ || rolling_shutter_; }
  // Exposure of observation o's row after its image's stamp (s; 0 for a global shutter).
  double RowTimeOffsetS(const FeatureObservation& o, bool right) const;
  // Move of observation o of the point p_W from its row's exposure to its frame's state time
  // (TimedObservation::row_shift, estimator_calibration.cpp); zero for a global shutter.
  Vec2 RowShift(const FeatureObservation& o, bool right, const Vec3& p_W) const;
  bool extrinsics_free_ = false;  // released in the current solve
  // Released in some solve since the last reset, so the prior may carry them. Until then they are
  // constant blocks of the marginalization too (the same prior over the other blocks, with 12
  // fewer dimensions and no extrinsic Jacobians: MarginalizationInfo::SetConstant).
  bool extrinsics_in_prior_ = false;
  bool td_free_ = false;          // td estimated in the current solve (estimate_td and the images move)
  std::shared_ptr<const ceres::CostFunction> td_prior_;
  std::shared_ptr<const ceres::CostFunction> ext_prior_[2];
  Timestamp StateTime(Timestamp t_cam) const;  // t_cam + td (t_cam when td is not in the factors)
  void CompleteNewestImu();  // re-cuts the newest interval once the IMU reaches its end
  bool ExtrinsicsExcited() const;
  bool TimeOffsetExcited() const;
  void UpdateCalibrationStats();
  // Reprojection factors of every track with depth, and the calibration priors.
  void AddVisualResiduals(const std::shared_ptr<const ceres::LossFunction>& loss, std::vector<Residual>* out);
  // Image-plane velocity of observation o of the point p_W (see estimator_calibration.cpp) and
  // the observation moved to its frame's state time at the current td.
  Vec2 ObservationVelocity(const FeatureObservation& o, bool right, const Vec3& p_W) const;
  Vec2 CorrectedXy(const FeatureObservation& o, bool right, const Vec3& p_W) const;
  // Body motion at a window frame's state time from its IMU samples, biases removed (rolling
  // shutter: dw_B, f_B; zero otherwise). Per window frame, refreshed before each solve.
  struct FrameMotion {
    Vec3 w_B = Vec3::Zero();   // angular rate
    Vec3 dw_B = Vec3::Zero();  // angular acceleration (the gyro's slope around the frame)
    Vec3 f_B = Vec3::Zero();   // specific force (accelerometer)
  };
  std::vector<std::optional<FrameMotion>> frame_motion_;
  void RefreshFrameMotion();

  WindowSlots<FrameState> frames_;  // window_size + 1 slots; frame k is frames_[k], k < count_
  int count_ = 0;                   // frames in the window
  FrameKey next_key_ = 0;           // the key of the next frame to enter the window
  FeatureManager features_;
  std::shared_ptr<MarginalizationPrior> prior_;
  std::vector<Residual> last_residuals_;
  InitState state_ = InitState::kWaiting;
  bool static_start_ = false;  // the last initialization found the platform at rest
  int segment_ = 0;            // resets so far: keyframes after the n-th reset belong to segment n
  bool marginalize_old_ = true;
  int bad_frames_ = 0;
  std::optional<imu::NavState> restart_state_;
  // Key of the frame where the estimator initialized, which carries the velocity/bias and gauge
  // priors (-1: none, or already marginalized into prior_).
  FrameKey init_prior_key_ = -1;
  std::shared_ptr<const ceres::CostFunction> init_prior_;       // velocity and biases
  std::shared_ptr<const ceres::CostFunction> init_pose_prior_;  // gauge: position and yaw

  ImuSamples imu_buffer_;
  ImuSamples init_imu_;  // samples seen before initialization (gravity, gyro bias)
  std::vector<StampedPose> finished_;
  EstimatorStats stats_;

  KeyframeData MakeKeyframeData(int frame, const CameraPoses& cams) const;
  bool keyframe_data_ = false;
  std::map<Timestamp, std::vector<TrackedFeature>> frame_features_;  // window frames' observations
  std::vector<KeyframeData> finished_data_;

  // state_covariance.cpp: the newest frame's covariance in the solved problem (hook in Optimize).
  // depths: the solve's inverse-depth blocks (eliminated first).
  void UpdateNewestCovariance(const std::vector<SolverState>& states);  // state_covariance.cpp (state.csv)
  bool state_covariance_ = false;
  std::optional<Mat15> newest_covariance_;
  Timestamp newest_covariance_t_ = -1;  // camera time of the frame it belongs to
};

}  // namespace dkvins::backend
