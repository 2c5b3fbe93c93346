#include "pipeline/bag_frame_source.h"

#include <algorithm>
#include <cstdlib>
#include <set>

#include <fmt/format.h>

#include "core/error.h"
#include "core/log.h"

namespace dkvins::pipeline {

namespace {
constexpr int kWarningsPerKind = 5;  // then one line says the rest are not shown
// Samples beyond these are damage, as in the EuRoC reader (EurocReadOptions).
constexpr double kMaxAbsGyro = 1e2, kMaxAbsAccel = 1e3;

bool IsImageType(const std::string& type) { return io::IsImageMessageType(type); }

std::string TopicList(const io::MessageBag& reader) {
  std::string s;
  for (const auto& t : reader.Topics()) s += fmt::format("{}{} ({})", s.empty() ? "" : ", ", t.topic, t.type);
  return s.empty() ? "none" : s;
}
}  // namespace

const std::vector<std::string>& EurocBagTopics() {
  static const std::vector<std::string> topics = {"/cam0/image_raw", "/cam1/image_raw", "/imu0"};
  return topics;
}

std::string BagSourceOptions::Check() const {
  if (stereo_tolerance_ns < 0) return "stereo_tolerance_ns must be >= 0";
  if (max_waiting_images < 2) return "max_waiting_images must be >= 2";
  return "";
}

BagFrameSource::BagFrameSource(const std::string& path, const BagSourceOptions& options)
    : options_(options), reader_(io::OpenMessageBag(path)) {
  const std::string err = options.Check();
  if (!err.empty()) throw ConfigError("bag source options: " + err);
  std::vector<std::string> topics = options.topics;
  if (topics.empty() && IsKalibrCamchain(options.calib)) {
    topics = CalibrationTopics(options.calib, options.imu_calib);
    for (const auto& c : reader_->connections())
      if (io::IsImuMessageType(c.type) && options.imu_calib.empty() && !topics.empty())
        throw ConfigError(fmt::format("{}: the bag has IMU topic {}: pass Kalibr's --imu imu.yaml with --calib {} "
                                      "(or --topics without it to run without the IMU)",
                                      path, c.topic, options.calib));
  }
  if (topics.empty()) topics = EurocBagTopics();
  ResolveTopics(topics);
  refs_ = reader_->Select({left_topic_, right_topic_, imu_topic_});
  for (size_t i = 0; i < refs_.size(); ++i) {
    const std::string& topic = reader_->Connection(refs_[i].connection)->topic;
    num_left_ += topic == left_topic_;
    end_of_[topic] = i + 1;
  }
  if (num_left_ == 0) throw DataError(path + ": topic " + left_topic_ + " has no messages");

  BagRigDescription rig;
  rig.bag_path = path;
  rig.num_cameras = right_topic_.empty() ? 1 : 2;
  rig.has_imu = !imu_topic_.empty();
  rig.euroc_topics = left_topic_ == EurocBagTopics()[0] && (right_topic_.empty() || right_topic_ == EurocBagTopics()[1]) &&
                     (imu_topic_.empty() || imu_topic_ == EurocBagTopics()[2]);
  // The first cam0 image tells the resolution (EuRoC's calibration is chosen only for 752x480).
  while (left_.empty() && next_ref_ < refs_.size()) ReadMessage();
  if (!left_.empty()) {
    rig.image_width = left_.front().grey.cols;
    rig.image_height = left_.front().grey.rows;
  }
  calibration_ = LoadBagRigCalibration(options.calib, options.imu_calib, rig);
  spdlog::info("{}: cam0 {}{}{}; calibration: {}", path, left_topic_, right_topic_.empty() ? "" : ", cam1 " + right_topic_,
               imu_topic_.empty() ? "" : ", imu " + imu_topic_, calibration_.source);
}

void BagFrameSource::ResolveTopics(const std::vector<std::string>& topics) {
  std::vector<std::string> images;
  for (const std::string& name : topics) {
    std::string type;
    for (const auto& c : reader_->connections())
      if (c.topic == name) type = c.type;
    if (type.empty())
      throw ConfigError(fmt::format("{}: no topic '{}' (--topics CAM0[,CAM1][,IMU]); the bag has: {}", reader_->path(),
                                    name, TopicList(*reader_)));
    for (const auto& c : reader_->connections())
      if (c.topic == name && !c.md5sum.empty() && c.md5sum != "*" && c.md5sum != io::RosMd5ForType(c.type) &&
          !io::RosMd5ForType(c.type).empty())
        throw DataError(fmt::format("{}: topic {} has type {} with MD5 {}, not the standard definition ({})",
                                    reader_->path(), name, c.type, c.md5sum, io::RosMd5ForType(c.type)));
    if (IsImageType(type)) {
      images.push_back(name);
    } else if (io::IsImuMessageType(type)) {
      if (!imu_topic_.empty())
        throw ConfigError(fmt::format("--topics: two IMU topics ({}, {}); give one", imu_topic_, name));
      imu_topic_ = name;
    } else {
      throw ConfigError(fmt::format("--topics: {} has type {}; dkvins reads sensor_msgs/Image, "
                                    "sensor_msgs/CompressedImage and sensor_msgs/Imu",
                                    name, type));
    }
  }
  if (images.empty() || images.size() > 2)
    throw ConfigError(fmt::format("--topics: {} image topics given; expected 1 (mono) or 2 (stereo: cam0,cam1)",
                                  images.size()));
  left_topic_ = images[0];
  if (images.size() == 2) right_topic_ = images[1];
}

void BagFrameSource::Warn(const std::string& kind, const std::string& message) {
  const int n = ++warnings_[kind];
  if (n <= kWarningsPerKind) spdlog::warn("{}", message);
  if (n == kWarningsPerKind) spdlog::warn("{}: further '{}' warnings are not shown", reader_->path(), kind);
}

void BagFrameSource::ReadMessage() {
  const io::BagMessageRef& ref = refs_[next_ref_++];
  io::BagMessage msg;
  std::string error;
  if (!reader_->Read(ref, &msg, &error)) {
    Warn("damaged chunk " + std::to_string(ref.chunk), error + "; its messages are skipped");
    return;
  }
  const std::string& topic = msg.connection->topic;
  const std::string where = fmt::format("{}: {} message at {:.6f} s", reader_->path(), topic, ToSeconds(msg.time));
  Timestamp stamp = 0;
  try {
    if (topic == imu_topic_) {
      const ImuSample s = io::DecodeImuMessage(msg.connection->type, msg.data, where);
      if (!s.gyro.allFinite() || !s.accel.allFinite() || s.gyro.cwiseAbs().maxCoeff() > kMaxAbsGyro ||
          s.accel.cwiseAbs().maxCoeff() > kMaxAbsAccel) {
        Warn("imu value", where + ": non-finite or absurd IMU values; sample dropped");
        return;
      }
      stamp = s.t;
      if (!AcceptStamp(topic, msg.time, where, &stamp)) return;
      imu_.push_back(s);
      imu_.back().t = stamp;
    } else {
      io::RosImage img = io::DecodeRosImage(msg.connection->type, msg.data, where);
      stamp = img.stamp;
      if (!AcceptStamp(topic, msg.time, where, &stamp)) return;
      img.stamp = stamp;
      (topic == left_topic_ ? left_ : right_).push_back(std::move(img));
      if (right_.size() > options_.max_waiting_images) DropOldestRight();  // cam0 stopped: bounded memory
    }
  } catch (const DataError& e) {
    Warn("undecodable " + topic, std::string(e.what()) + "; message skipped");
    return;
  }
  last_stamp_[topic] = stamp;
}

bool BagFrameSource::AcceptStamp(const std::string& topic, Timestamp record_time, const std::string& where,
                                 Timestamp* stamp) {
  if (*stamp == 0) {  // drivers that leave header.stamp unset: the recorder's receive time is all there is
    Warn("zero stamp " + topic, fmt::format("{}: header stamp is 0; using the record time (receive time, later "
                                            "than the exposure)", where));
    *stamp = record_time;
  }
  const auto last = last_stamp_.find(topic);
  if (last != last_stamp_.end() && *stamp <= last->second) {
    Warn("stamp order", fmt::format("{}: stamp {} is not after the previous {}; dropped", where, *stamp, last->second));
    return false;
  }
  return true;
}

std::pair<Timestamp, Timestamp> BagFrameSource::FrameTimeSpan(int n) const {
  std::pair<Timestamp, Timestamp> span{0, 0};
  int seen = 0;
  for (const auto& r : refs_) {
    if (reader_->Connection(r.connection)->topic != left_topic_) continue;
    (seen == 0 ? span.first : span.second) = r.time + calibration_.cam_time_shift_ns;
    if (seen == 0) span.second = span.first;
    if (++seen == n) break;
  }
  return span;
}

bool BagFrameSource::Decided(Timestamp left_t) const {
  if (left_.size() >= options_.max_waiting_images) return true;
  // A stream whose last message has been read holds no more (end_of_: index past its last).
  const auto ended = [&](const std::string& topic) {
    const auto it = end_of_.find(topic);
    return it == end_of_.end() || next_ref_ >= it->second;
  };
  const bool right_known =
      ended(right_topic_) || (!right_.empty() && right_.back().stamp > left_t + options_.stereo_tolerance_ns);
  const bool imu_known = ended(imu_topic_) ||
                         (!imu_.empty() && imu_.back().t > left_t + calibration_.cam_time_shift_ns + kImuPastFrame);
  return right_known && imu_known;
}

void BagFrameSource::DropOldestRight() {
  Warn("unpaired right", fmt::format("{}: {} image at {} has no {} partner; ignored", reader_->path(), right_topic_,
                                     right_.front().stamp, left_topic_));
  right_.pop_front();
}

cv::Mat BagFrameSource::TakeRightPartner(Timestamp left_t) {
  // Nearest right stamp within the tolerance; right images before it have no partner.
  long best = -1;
  Timestamp best_dt = options_.stereo_tolerance_ns + 1;
  for (size_t i = 0; i < right_.size() && right_[i].stamp <= left_t + options_.stereo_tolerance_ns; ++i) {
    const Timestamp dt = std::llabs(right_[i].stamp - left_t);
    if (dt <= options_.stereo_tolerance_ns && dt < best_dt) {
      best = static_cast<long>(i);
      best_dt = dt;
    }
  }
  const Timestamp drop_before = best >= 0 ? right_[static_cast<size_t>(best)].stamp : left_t - options_.stereo_tolerance_ns;
  while (!right_.empty() && right_.front().stamp < drop_before) DropOldestRight();
  if (best < 0) {
    Warn("unpaired left", fmt::format("{}: no {} image within {} ns of {} frame {}; frame kept as mono", reader_->path(),
                                      right_topic_, options_.stereo_tolerance_ns, left_topic_, left_t));
    return {};
  }
  cv::Mat right = std::move(right_.front().grey);
  right_.pop_front();
  return right;
}

ImuSamples BagFrameSource::TakeImu(Timestamp from, Timestamp to, Timestamp frame_t) {
  ImuSamples out;
  for (const ImuSample& s : imu_)
    if (s.t > from && s.t <= to) out.push_back(s);
  // The next frame starts at this one: older samples are no longer needed.
  while (!imu_.empty() && imu_.front().t <= frame_t) imu_.pop_front();
  return out;
}

bool BagFrameSource::Next(FrameInput* out) {
  // Once cam0's last message is read and sent, the rest of the bag (IMU, cam1) is not needed.
  while (next_ref_ < refs_.size() && (left_.empty() || !Decided(left_.front().stamp)) &&
         !(left_.empty() && next_ref_ >= end_of_[left_topic_]))
    ReadMessage();
  if (left_.empty()) return false;
  io::RosImage left = std::move(left_.front());
  left_.pop_front();
  *out = FrameInput();
  const Timestamp t = left.stamp + calibration_.cam_time_shift_ns;  // on the IMU's clock
  out->t = t;
  out->has_images = true;
  if (!imu_topic_.empty()) out->imu = TakeImu(prev_frame_t_ < 0 ? t - kFirstFrameImuLead - 1 : prev_frame_t_, t + kImuPastFrame, t);
  prev_frame_t_ = t;
  if (!right_topic_.empty()) out->right = TakeRightPartner(left.stamp);
  const auto size_ok = [&](const cv::Mat& img, int cam) {
    const Camera& c = calibration_.cameras[static_cast<size_t>(cam)].camera;
    if (img.cols == c.width() && img.rows == c.height()) return true;
    Warn("image size", fmt::format("{}: cam{} image at {} is {}x{}, the calibration says {}x{}", reader_->path(), cam,
                                   left.stamp, img.cols, img.rows, c.width(), c.height()));
    return false;
  };
  if (!size_ok(left.grey, 0)) {
    out->skip = true;
    return true;
  }
  out->left = std::move(left.grey);
  if (!out->right.empty() && !size_ok(out->right, 1)) out->right.release();
  return true;
}

}  // namespace dkvins::pipeline
