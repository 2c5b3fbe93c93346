// Inputs of the pipeline, frame by frame: either images (to be tracked) or ready-made
// feature observations (feature-track logs, feature-level simulation), each with the IMU
// samples since the previous frame.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "camera/camera.h"
#include "core/diagnostics.h"
#include "core/feature_frame.h"
#include "core/measurements.h"
#include "io/euroc_dataset.h"

namespace dkvins::pipeline {

// IMU window of a frame from an image source: the first frame also gets the samples of the
// kFirstFrameImuLead before it; every frame gets those up to kImuPastFrame after it (the sample
// past the frame lets the interval end be interpolated; overlaps are dropped downstream).
constexpr Timestamp kFirstFrameImuLead = 500'000'000;  // 0.5 s
constexpr Timestamp kImuPastFrame = 20'000'000;        // 20 ms

struct FrameInput {
  Timestamp t = 0;
  ImuSamples imu;                  // samples in (previous frame, t]; the first frame gets ~0.5 s before it
  bool has_images = false;
  cv::Mat left, right;             // when has_images
  FeatureFrame features;           // when !has_images
  bool skip = false;               // unreadable input: the frame carries only IMU
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual bool Next(FrameInput* out) = 0;  // false at the end
  virtual int size() const = 0;            // number of frames
  virtual const std::vector<CameraCalibration>& cameras() const = 0;
  virtual const ImuNoise& imu_noise() const = 0;
  virtual bool has_imu() const = 0;
};

// Images and IMU of an EuRoC ASL, TUM-VI or UZH-FPV folder.
class EurocFrameSource : public FrameSource {
 public:
  explicit EurocFrameSource(const std::string& dir, const io::EurocReadOptions& options = {});
  explicit EurocFrameSource(io::EurocDataset dataset);  // read by another layout's reader (UZH-FPV)
  bool Next(FrameInput* out) override;
  int size() const override { return static_cast<int>(dataset_.frames().size()); }
  const std::vector<CameraCalibration>& cameras() const override { return dataset_.cameras(); }
  const ImuNoise& imu_noise() const override { return dataset_.imu_noise(); }
  bool has_imu() const override { return dataset_.has_imu(); }
  const io::EurocDataset& dataset() const { return dataset_; }

 private:
  io::EurocDataset dataset_;
  size_t next_ = 0;
  Diagnostics image_diag_;
};

// Ready-made feature frames (feature-track logs, feature-level simulation).
class FeatureFrameSource : public FrameSource {
 public:
  FeatureFrameSource(std::vector<FeatureFrame> frames, ImuSamples imu, std::vector<CameraCalibration> cameras,
                     ImuNoise noise);
  bool Next(FrameInput* out) override;
  int size() const override { return static_cast<int>(frames_.size()); }
  const std::vector<CameraCalibration>& cameras() const override { return cameras_; }
  const ImuNoise& imu_noise() const override { return noise_; }
  bool has_imu() const override { return !imu_.empty(); }

 private:
  std::vector<FeatureFrame> frames_;
  ImuSamples imu_;
  std::vector<CameraCalibration> cameras_;
  ImuNoise noise_;
  size_t next_ = 0, imu_next_ = 0;
};

struct BagSourceOptions;

// Opens PATH by its layout (io/dataset_layout.h). A UZH-FPV folder takes its calibration from
// `bag.calib` [+ `bag.imu_calib`] or the camchain*.yaml + imu*.yaml it holds; a TUM-VI folder from
// `bag.calib`, else its dso/camchain.yaml + dso/imu_config.yaml, else its sensor.yaml files.
// Opens PATH as a ROS bag when it is a .bag file (or starts with "#ROSBAG") (pipeline/bag_frame_source.h; `bag` gives its
// topics and calibration, default EuRoC's); as an EuRoC folder (calibration: its sensor.yaml
// files, or `bag.calib` [+ `bag.imu_calib`]: Kalibr camchain.yaml + imu.yaml, Basalt calib.json
// or a sensor.yaml folder, pipeline/bag_calibration.h); as the feature-level simulation
// (`dkvins sim --features-only`) when it holds mav0/features0/data.csv and no
// mav0/cam0/data.csv; or as a feature-track csv log (EqVIO format) when PATH is a .csv file.
std::unique_ptr<FrameSource> OpenFrameSource(const std::string& path);
std::unique_ptr<FrameSource> OpenFrameSource(const std::string& path, const BagSourceOptions& bag);

// The images, IMU and ground truth of an EuRoC ASL, TUM-VI or UZH-FPV folder, with the
// calibration chosen as OpenFrameSource does (`bag.calib`, `bag.imu_calib`: --calib, --imu).
io::EurocDataset OpenImageDataset(const std::string& path);  // no --calib
io::EurocDataset OpenImageDataset(const std::string& path, const BagSourceOptions& bag);

// IMU samples of `imu` (sorted) in (t_prev, t]; for the first frame (t_prev < 0) those in [t - lead, t].
ImuSamples ImuForFrame(const ImuSamples& imu, Timestamp t_prev, Timestamp t, size_t* cursor);

}  // namespace dkvins::pipeline
