// Multi-state constraint Kalman filter (Mourikis & Roumeliotis 2007) behind backend::VioEstimator:
// an error-state EKF over the IMU state (pose, velocity, biases) and a window of cloned IMU
// poses, one per moving frame. Features are not in the state: when a track ends, or its oldest
// observation is in the clone about to be marginalized, it is triangulated over the clones, its
// measurement Jacobian projected onto the null space of the point, gated (chi-square) and all
// gated features are stacked, QR-compressed and applied in one Joseph-form update.
// First-estimate Jacobians (Li & Mourikis 2013) keep yaw and global position unobservable.
// Stereo: the right camera is a second observation of the same feature.
// SLAM features (msckf.max_slam_features > 0, msckf_slam.cpp): tracks that span the window are
// kept in the state as anchored inverse depth and updated by each later observation.
//
// Online calibration (estimator.estimate_td / estimate_extrinsics, the sliding window's options):
// the camera-IMU time offset td (t_imu = t_cam + td) and the extrinsics T_B_C of the cameras in
// use are filter states between the IMU block and the clones (filter_state.h), started from the
// initializer's estimates with the prior sigmas td_sigma_s, extrinsic_sigma_*. Each frame is
// cloned at t_cam + td_hat (IMU clock; the IMU past the newest sample is held, imu_interval.h);
// outputs are stamped there, as the sliding window stamps them.
//
// Initialization reuses the sliding-window estimator (backend::Estimator: static, moving stereo
// and mono SfM initializers): it runs until it has tracked MsckfOptions::init_settle_frames
// frames, then its newest state seeds the filter. At rest (small feature motion, quiet gyro) a
// zero-velocity / no-motion update replaces the clone. Failure checks as the sliding window's
// (speed, biases, position jump, IMU gap, lost tracking) restart the initialization, as a new
// segment.
#pragma once
#include <map>
#include <memory>
#include <unordered_map>
#include <vector>

#include <Eigen/Cholesky>

#include "backend/estimator.h"
#include "backend/estimator_options.h"
#include "backend/observation_whitening.h"
#include "backend/vio_estimator.h"
#include "camera/camera.h"
#include "filter/feature_measurement.h"
#include "filter/feature_triangulation.h"
#include "filter/filter_state.h"
#include "filter/msckf_options.h"
#include "filter/null_space_information.h"
#include "filter/slam_feature.h"

namespace dkvins::filter {

class Msckf : public backend::VioEstimator {
 public:
  Msckf(const backend::EstimatorOptions& options, const MsckfOptions& msckf,
        const std::vector<CameraCalibration>& cameras, const ImuNoise& imu_noise);

  void ProcessFrame(const FeatureFrame& frame, const ImuSamples& imu) override;
  std::optional<StampedPose> LatestPose() const override;
  std::optional<imu::NavState> LatestState() const override;
  std::vector<StampedPose> TakeFinishedKeyframes() override;
  std::vector<StampedPose> WindowKeyframes() const override;
  const backend::EstimatorStats& stats() const override { return stats_; }
  Timestamp ImuClockStamp(Timestamp t_cam) const override;
  void EnableKeyframeData(bool on) override;
  std::vector<KeyframeData> TakeFinishedKeyframeData() override;
  std::vector<KeyframeData> WindowKeyframeData() const override;
  // The IMU block of P in state.csv's order (the initializer's while it runs); P is always kept,
  // so turning it on costs only the copy.
  void EnableStateCovariance(bool on) override;
  std::optional<backend::Mat15> LatestStateCovariance() const override;

  // Starts the filter at a known state, skipping the initializer (tests with ground truth; a warm
  // start), with the fixed msckf.init_*_sigma covariance, or with handover_covariance.h's from
  // `window_covariance` (state_covariance.h order) when given (the hand-over from the initializer).
  void StartFromState(const imu::NavState& x, Timestamp t,
                      const std::optional<backend::Mat15>& window_covariance = std::nullopt);
  bool tracking() const { return !init_; }
  // Filter state (valid while tracking()): for tests (NEES) and diagnostics.
  const FilterState& state() const { return s_; }
  // SLAM features initialized into the state since the start (diagnostics).
  int slam_features_initialized() const { return slam_initialized_; }
  // The chi-square gate since the start: features tested, rejected, and the sum of their
  // Mahalanobis distances d2 and degrees of freedom. With the noise the filter assumes, d2 / dof
  // averages 1 and ~(1 - chi2_probability) are rejected; far below 1, the assumed pixel sigma
  // overstates the residuals (and the gate rejects nothing).
  struct GateStats {
    long tested = 0, rejected = 0;
    double sum_d2 = 0, sum_dof = 0;
    double MeanD2PerDof() const { return sum_dof > 0 ? sum_d2 / sum_dof : 0.0; }
  };
  const GateStats& gate_stats() const { return gate_stats_; }

 private:
  struct TrackObservation {
    Timestamp t = 0;  // clone time
    Vec2 xy0 = Vec2::Zero();
    bool has_right = false;
    Vec2 xy1 = Vec2::Zero();
    double dt_row0 = 0.0, dt_row1 = 0.0;  // rolling shutter: row exposure after the stamp, s
  };
  using Track = std::vector<TrackObservation>;
  struct Candidate {  // a feature chosen for an update
    FeatureId id = 0;
    std::vector<FeatureObservation> obs;
    bool lost = false;  // its track ended (else: it reached the oldest clone)
  };
  struct SlamInit {  // a track that joins the state after this frame's update
    SlamFeature f;
    FeatureLinearization seen;  // the 3 rows that fix the point (ProjectOutFeature's `seen`)
  };
  // Rows of one frame's update, gated, before they are stacked.
  struct UpdateRows {
    // MSCKF features: their null-space rows' normal equations A (lower triangle), b over
    // CalibrationAndCloneColumns() (index_of: state column -> its index there, else -1).
    MatX A;
    VecX b;
    std::vector<int> index_of;
    int features = 0;
    std::vector<FeatureLinearization> accepted;  // null-space rows of the SLAM initializations
    int rows = 0;  // null-space rows of both
    std::vector<FeatureLinearization> slam_obs;  // observations of SLAM features
    int slam_rows = 0;
    std::vector<SlamInit> inits;
    std::vector<FeatureId> slam_rejected;  // SLAM features whose observation failed the gate
  };
  // What an MSCKF feature is gated with: P over the calibration and clone columns (its rows are
  // zero on the IMU and the SLAM features) and its Cholesky factor.
  struct GateCovariance {
    std::vector<int> cols;
    MatX P;
    Eigen::LLT<MatX> llt;
  };
  std::vector<int> CalibrationAndCloneColumns() const;

  // msckf.cpp: life cycle, propagation, outputs.
  void StepInitializer(const FeatureFrame& frame, const ImuSamples& imu);
  void BufferImu(const ImuSamples& imu);
  // false: a gap between samples longer than max_imu_gap_s. *gyro: the raw rate at t.
  bool Propagate(Timestamp t, Vec3* gyro);
  double LongestImuGapS(Timestamp t) const;  // between the raw samples over (filter time, t]
  bool IsStatic(const FeatureFrame& frame) const;
  std::string DetectFailure(const Vec3& previous_position, int features_in_frame);
  void Restart(const std::string& reason);
  void MarginalizeOldestClones();
  bool IsKeyframe(const Clone& c) const;
  KeyframeData MakeKeyframeData(const Clone& c) const;

  // msckf_calibration.cpp: the time offset and extrinsics states.
  // Sets s_'s calibration (the initializer's estimates, else the options') and grows s_.P by
  // their prior covariance; called with P holding the IMU block only.
  void StartCalibration();
  Timestamp StateTime(Timestamp t_cam) const;  // t_cam + td_hat, after the filter time
  void CloneNewestState(Timestamp t_cam, const Vec3& gyro);  // AugmentClone with td's Jacobian
  void UpdateCalibrationStats();
  // The extrinsic rotations are always estimated; the translations only while the clones rotate
  // about two axes by extrinsic_min_rotation_deg (the sliding window's test,
  // backend::SecondAxisRotationDeg): about one axis the translation along it is unobservable
  // (Yang et al. 2019) and the filter drifts along it (and, released in the other two, still
  // loses accuracy on the easy simulation). Held, they are updated as if fixed.
  bool ExtrinsicTranslationsExcited() const;
  void RecordKeyframeTd(Timestamp t);

  // msckf_update.cpp: measurements.
  void AddObservations(const FeatureFrame& frame);
  void UpdateWithFeatures(const FeatureFrame& frame);
  std::vector<Candidate> SelectFeatures(const FeatureFrame& frame, const std::map<Timestamp, int>& clone_of);
  bool LinearizeCandidate(const Candidate& c, SparseFeatureRows* f, bool* low_parallax);
  void AddMsckfFeature(const SparseFeatureRows& f, UpdateRows* u) const;
  Triangulation TriangulateCandidate(const Candidate& c) const;
  // While not excited, as if fixed: cam0's translation in mono, cam1's in stereo (it holds the rig;
  // cam0 is estimated against it through the stereo baseline).
  void HoldExtrinsicTranslations(FeatureLinearization* f) const;
  bool Cam0TranslationHeld() const;  // mono and not excited (SLAM anchors then give it no column)
  // Fisheye lenses: each observation's two rows (r, H_x, H_f) times W sigma, W its lens's square-root
  // information (backend/observation_whitening.h) and sigma = pixel_sigma / focal_px, so that every
  // row keeps the one noise sigma^2 the gate and the update assume. Pinhole lenses: unchanged,
  // or by their lens too with msckf.whiten_pinhole_by_lens.
  void WhitenByLens(const std::vector<FeatureObservation>& obs, FeatureLinearization* f) const;
  // sigma W of one observation (identity: the single W), with msckf.whiten_pinhole_by_lens for
  // pinhole lenses too: J / focal_px, J = d uv / d xy of the lens there.
  Mat2 LensWhitening(int cam, const Vec2& xy) const;
  // Both extrinsics estimated: a stereo track is used as its cameras' two tracks while the
  // rotations are uncertain (per_camera_extrinsic_sigma_rad), and later when it failed.
  bool StereoGeometryUncertain() const;
  bool AddPerCameraFeatures(const Candidate& c, UpdateRows* u);
  // The chi-square gate of a null-space-projected feature (zero on the IMU columns).
  bool PassesGate(const FeatureLinearization& f, const GateCovariance& gate, FeatureId id);
  // The same from the rows before the projection (null_space_information.h).
  bool PassesGate(const SparseFeatureRows& f, FeatureId id);
  bool GateAccepts(double d2, int dof, FeatureId id);
  void ApplyUpdate(UpdateRows* u);

  // msckf_slam.cpp: SLAM features (slam_feature.h).
  bool IsSlamFeature(FeatureId id) const;
  void RemoveLostSlamFeatures(const FeatureFrame& frame);  // not seen in this frame
  // This frame's observations of the SLAM features: one EKF measurement each, gated.
  void LinearizeSlamObservations(const FeatureFrame& frame, UpdateRows* u);
  // Delayed initialization of a track that spans the window: triangulated over the clones, its
  // null-space part gated as an MSCKF feature (into u->accepted), the rest kept for AddSlamFeatures.
  bool LinearizeSlamInit(const Candidate& c, const GateCovariance& gate, UpdateRows* u);
  // The initialized features join the state after the update dx (Li & Mourikis: the 3 rows
  // r1 = H_x1 dx + H_f1 df + n1 give df and its covariance from the updated P).
  void AddSlamFeatures(const std::vector<SlamInit>& inits, const VecX& dx);
  void RemoveSlamFeatures(const std::vector<FeatureId>& ids);
  // Before the oldest clone is marginalized: its SLAM features move to the newest clone.
  void ReanchorSlamFeatures();
  void RecordSlamPoints();  // points_ (keyframe data) of the SLAM features
  // Observations of one track as FeatureObservations (clone indices), stereo rays included.
  std::vector<FeatureObservation> ToObservations(const Track& track, const std::map<Timestamp, int>& clone_of) const;
  bool ZeroVelocityUpdate();
  double Chi2Threshold(int dof);  // cached ChiSquareQuantile(dof, chi2_probability)

  backend::EstimatorOptions options_;
  MsckfOptions msckf_;
  std::vector<CameraCalibration> cameras_;
  backend::ObservationWhitening whitening_;  // estimator.whiten_by_lens at msckf.pixel_sigma
  ImuNoise raw_noise_, noise_;  // as read; scaled by the estimator's noise scales
  bool stereo_ = false;
  bool td_active_ = false;  // frames are shifted by td (estimated, or a non-zero fixed td_s)
  Timestamp last_cam_t_ = 0;  // camera stamp of the newest frame the filter took
  bool extrinsic_translations_free_ = false;  // in this frame's update

  std::unique_ptr<backend::Estimator> init_;  // non-null until the filter starts
  int init_tracked_frames_ = 0;
  FilterState s_;
  ImuSamples imu_buffer_;
  std::map<FeatureId, Track> tracks_;
  std::unordered_map<FeatureId, Vec2> prev_xy_;  // previous frame's observations (static test)
  std::unordered_map<FeatureId, Vec3> points_;   // last triangulated position of a feature
  std::map<Timestamp, std::vector<TrackedFeature>> clone_features_;  // for keyframe data
  Timestamp last_keyframe_t_ = 0;
  std::unordered_map<FeatureId, Vec2> last_keyframe_xy_;  // features of the last keyframe handed on
  int bad_frames_ = 0;
  int segment_ = 0;
  bool keyframe_data_ = false;
  bool state_covariance_ = false;
  std::vector<StampedPose> finished_;
  std::vector<KeyframeData> finished_data_;
  backend::EstimatorStats stats_;
  std::vector<double> chi2_;  // by degrees of freedom
  int slam_initialized_ = 0;
  GateStats gate_stats_;
};

}  // namespace dkvins::filter
