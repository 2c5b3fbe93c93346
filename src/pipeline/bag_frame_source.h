// Frames from a ROS bag (io/rosbag) or a rosbag2 sqlite3 bag (io/rosbag2): stereo pairs by header stamp from two image topics (or one
// for mono), the IMU samples of a third topic between frames, streamed message by message in
// time order (memory: the bag's index plus a few chunks and the images not yet paired).
// It reproduces EurocFrameSource on the same data: a bag written from an EuRoC folder gives the
// same frames, images and IMU samples, hence the same trajectory.
#pragma once
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "io/rosbag/message_bag.h"
#include "io/rosbag/ros_messages.h"
#include "pipeline/bag_calibration.h"
#include "pipeline/frame_source.h"

namespace dkvins::pipeline {

// EuRoC's topic names, the default of `dkvins run --topics`.
const std::vector<std::string>& EurocBagTopics();

struct BagSourceOptions {
  // Image topics in camera order (cam0, then cam1 for stereo) and at most one IMU topic, in
  // any order: their message types tell which is which. Empty: the calibration's rostopic
  // keys (Kalibr), else EuRoC's topics.
  std::vector<std::string> topics;
  std::string calib;      // pipeline/bag_calibration.h; "" = EuRoC's when the bag is an EuRoC bag
  std::string imu_calib;  // Kalibr imu.yaml, with a Kalibr camchain as `calib`
  Timestamp stereo_tolerance_ns = 1'000'000;
  // A left image waits for its right partner and the IMU past it; if this many images wait (a
  // stream stopped), the oldest is sent with what is there (right images: dropped), so memory
  // stays bounded.
  size_t max_waiting_images = 50;
  std::string Check() const;  // "" when valid
};

class BagFrameSource : public FrameSource {
 public:
  // Throws DataError (damaged bag) or ConfigError (topics, calibration) naming the file.
  BagFrameSource(const std::string& path, const BagSourceOptions& options = {});
  bool Next(FrameInput* out) override;
  int size() const override { return num_left_; }
  const std::vector<CameraCalibration>& cameras() const override { return calibration_.cameras; }
  const ImuNoise& imu_noise() const override { return calibration_.imu_noise; }
  bool has_imu() const override { return !imu_topic_.empty(); }
  const std::string& calibration_source() const { return calibration_.source; }
  const io::MessageBag& reader() const { return *reader_; }
  // Record times of the first and of the n-th cam0 message (n <= 0: the last), on the IMU clock:
  // the time span of the frames, known before reading them.
  std::pair<Timestamp, Timestamp> FrameTimeSpan(int n) const;

 private:
  void ResolveTopics(const std::vector<std::string>& topics);
  void ReadMessage();                       // the next indexed message into the queues
  // Header stamp 0 -> record time; false (warned) when it does not increase on its topic.
  bool AcceptStamp(const std::string& topic, Timestamp record_time, const std::string& where, Timestamp* stamp);
  bool Decided(Timestamp left_t) const;     // right partner and IMU past the frame are known
  cv::Mat TakeRightPartner(Timestamp left_t);
  void DropOldestRight();  // with a warning
  ImuSamples TakeImu(Timestamp from, Timestamp to, Timestamp frame_t);
  void Warn(const std::string& kind, const std::string& message);

  BagSourceOptions options_;
  std::unique_ptr<io::MessageBag> reader_;
  std::string left_topic_, right_topic_, imu_topic_;
  RigCalibration calibration_;
  std::vector<io::BagMessageRef> refs_;
  size_t next_ref_ = 0;
  std::map<std::string, size_t> end_of_;  // per topic: index in refs_ past its last message
  int num_left_ = 0;
  std::deque<io::RosImage> left_, right_;
  std::deque<ImuSample> imu_;
  std::map<std::string, Timestamp> last_stamp_;  // per topic: stamps must increase
  Timestamp prev_frame_t_ = -1;
  std::map<std::string, int> warnings_;  // per kind, to cap repeated warnings
};

}  // namespace dkvins::pipeline
