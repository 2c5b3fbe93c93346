// Reader for EuRoC ASL folders (mav0/cam0, cam1, imu0, state_groundtruth_estimate0), TUM-VI's
// variant of it (ground truth in mav0/mocap0/data.csv: t, p, q; io/dataset_layout.h), and the
// in-memory sequence other layouts' readers build (io/uzhfpv_dataset.h: FromParts).
//
// Robust to damaged data: malformed csv rows, NaN/Inf or absurd values, duplicate or
// out-of-order timestamps and rows whose image file is missing are dropped with a warning
// "file:line: ..." collected in diagnostics(); IMU gaps are reported with their length.
// Missing essentials (mav0/cam0, its data.csv, any present sensor's sensor.yaml) or a
// malformed sensor.yaml throw DataError naming the path (and key/line).
#pragma once
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/camera.h"
#include "core/diagnostics.h"
#include "core/lie.h"
#include "core/measurements.h"
#include "core/time.h"

namespace dkvins::io {

struct EurocReadOptions {
  Timestamp stereo_tolerance_ns = 1'000'000;  // cam0/cam1 stamps closer than this form a pair
  double imu_gap_factor = 3.0;                // warn when dt > factor * (1 / imu rate_hz)
  double max_abs_accel = 1e3;                 // m/s^2: larger |component| -> row dropped
  double max_abs_gyro = 1e2;                  // rad/s
  bool read_ground_truth = true;
  // false: cam0/data.csv may be absent (feature-level simulation: features0/ instead of images).
  bool images_required = true;
  // Calibration from elsewhere (`dkvins run --calib` Kalibr / Basalt files): when `cameras` is
  // not empty the cameras' sensor.yaml files are not read (cam1 is used when the folder has it
  // and `cameras` has two), `imu_noise` (when `has_imu_noise`) replaces imu0/sensor.yaml, and the
  // image stamps move onto the IMU clock: t = t_cam + cam_time_shift_ns.
  std::vector<CameraCalibration> cameras;
  bool has_imu_noise = false;
  ImuNoise imu_noise;
  Timestamp cam_time_shift_ns = 0;
  std::string Check() const;  // "" when valid
};

struct StereoFrameRef {
  Timestamp t = 0;  // cam0 stamp
  std::string left_path, right_path;
  bool has_right = false;
};

struct TimedImage {
  Timestamp t = 0;
  std::string path;
};

struct FileLine {
  std::string file;
  int line = 0;
};

// Stamps of the IMU rows accepted so far (AcceptImuSample).
struct ImuOrder {
  Timestamp last = 0;
  bool have_last = false;
};

// The checks every reader applies to an IMU row: |gyro|, |accel| components within the options'
// bounds and stamps increasing (false, with a warning at `where`: drop the row); a gap longer
// than options.imu_gap_factor periods of rate_hz is warned about.
bool AcceptImuSample(const ImuSample& s, const EurocReadOptions& options, double rate_hz, const FileLine& where,
                     ImuOrder* order, Diagnostics* diag);

// Names in the pairing warnings: the cameras ("cam0", "cam1") and the file listing the right images.
struct PairingNames {
  std::string left, right, right_list;
};

// One frame per left image (increasing t); each gets the nearest right image within
// tolerance_ns, each right image used once. Left images without a partner stay mono and right
// images without one are dropped, each with a warning on names.right_list.
std::vector<StereoFrameRef> PairStereoImages(const std::vector<TimedImage>& left, const std::vector<TimedImage>& right,
                                             const PairingNames& names, Timestamp tolerance_ns, Diagnostics* diag);

class EurocDataset {
 public:
  // dir: a folder containing mav0/, or the mav0 folder itself. Throws DataError / ConfigError.
  static EurocDataset Open(const std::string& dir, const EurocReadOptions& options = {});

  // A sequence another layout's reader has read (UZH-FPV): the same accessors as an opened folder.
  struct Parts {
    std::string root;  // what mav0_dir() returns: the folder read
    std::vector<CameraCalibration> cameras;
    bool has_imu = false;
    ImuNoise imu_noise;
    std::vector<StereoFrameRef> frames;
    ImuSamples imu;
    std::vector<GroundTruthState> ground_truth;
    std::string ground_truth_path;
    Diagnostics diagnostics;
    SE3 T_B_I;  // IMU -> body (identity unless the imu0 sensor.yaml says otherwise)
  };
  static EurocDataset FromParts(Parts parts);

  const std::string& mav0_dir() const { return parts_.root; }
  // cam0, then cam1 when present.
  const std::vector<CameraCalibration>& cameras() const { return parts_.cameras; }
  bool is_stereo() const { return parts_.cameras.size() > 1; }
  bool has_imu() const { return parts_.has_imu; }
  const ImuNoise& imu_noise() const { return parts_.imu_noise; }
  const SE3& T_B_I() const { return parts_.T_B_I; }
  const std::vector<StereoFrameRef>& frames() const { return parts_.frames; }  // increasing t
  int NumStereoPairs() const;
  const ImuSamples& imu() const { return parts_.imu; }  // strictly increasing t
  const std::vector<GroundTruthState>& ground_truth() const { return parts_.ground_truth; }
  const std::string& ground_truth_path() const { return parts_.ground_truth_path; }  // "" if none
  const Diagnostics& diagnostics() const { return parts_.diagnostics; }

  // Loads the frame's images as 8-bit grey. False (with a warning in *diag if given, else logged)
  // when an image is unreadable/truncated or its size differs from the calibration resolution.
  bool LoadImages(const StereoFrameRef& frame, cv::Mat* left, cv::Mat* right, Diagnostics* diag = nullptr) const;
  // IMU samples with t0 < t <= t1.
  ImuSamples ImuBetween(Timestamp t0, Timestamp t1) const;

 private:
  EurocDataset() = default;

  Parts parts_;  // what was read
  EurocReadOptions options_;
};

// Loads one image as 8-bit grey and checks its size; empty Mat + warning on failure.
cv::Mat LoadGreyImage(const std::string& path, int expected_width, int expected_height, Diagnostics* diag);

}  // namespace dkvins::io
