#include "pipeline/frame_source.h"

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "core/log.h"
#include "io/dataset_layout.h"
#include "io/feature_track_reader.h"
#include "io/kalibr_yaml.h"
#include "io/rosbag/bag_reader.h"
#include "io/rosbag2/sqlite_bag.h"
#include "pipeline/bag_frame_source.h"
#include "io/sim_feature_reader.h"
#include "io/uzhfpv_dataset.h"

namespace dkvins::pipeline {

ImuSamples ImuForFrame(const ImuSamples& imu, Timestamp t_prev, Timestamp t, size_t* cursor) {
  const Timestamp from = t_prev < 0 ? t - kFirstFrameImuLead : t_prev;
  size_t i = *cursor;
  while (i < imu.size() && imu[i].t < from) ++i;
  ImuSamples out;
  // Include the last sample at or before `from`, so the interval can be interpolated.
  if (i > 0 && (i == imu.size() || imu[i].t > from)) out.push_back(imu[i - 1]);
  while (i < imu.size() && imu[i].t <= t) out.push_back(imu[i++]);
  if (i < imu.size()) out.push_back(imu[i]);  // first sample after t: lets the interval end be interpolated
  *cursor = i;
  return out;
}

EurocFrameSource::EurocFrameSource(const std::string& dir, const io::EurocReadOptions& options)
    : dataset_(io::EurocDataset::Open(dir, options)) {}

EurocFrameSource::EurocFrameSource(io::EurocDataset dataset) : dataset_(std::move(dataset)) {}

namespace {
// The rig calibration of an image folder from Kalibr / Basalt files (`dkvins run --dataset DIR
// --calib ...`, or the files a TUM-VI / UZH-FPV folder ships) instead of sensor.yaml files.
io::EurocReadOptions ExternalCalibration(BagRigDescription rig, const BagSourceOptions& bag) {
  if (rig.num_cameras > 1 && IsKalibrCamchain(bag.calib) && io::ReadKalibrCamchain(bag.calib).size() < 2) rig.num_cameras = 1;
  const RigCalibration cal = LoadBagRigCalibration(bag.calib, bag.imu_calib, rig);
  spdlog::info("calibration: {}", cal.source);
  io::EurocReadOptions ro;
  ro.cameras = cal.cameras;
  ro.has_imu_noise = rig.has_imu;
  ro.imu_noise = cal.imu_noise;
  ro.cam_time_shift_ns = cal.cam_time_shift_ns;
  return ro;
}

BagRigDescription AslRig(const std::filesystem::path& mav0) {
  namespace fs = std::filesystem;
  BagRigDescription rig;
  rig.bag_path = mav0.string();
  rig.num_cameras = fs::is_directory(mav0 / "cam1") ? 2 : 1;
  rig.has_imu = fs::is_directory(mav0 / "imu0");
  return rig;
}

// --calib (and --imu) when given, else the Kalibr files the folder ships (io/dataset_layout.h).
BagSourceOptions LayoutCalibration(const std::string& path, io::DatasetLayout layout, const BagSourceOptions& bag) {
  if (!bag.calib.empty()) return bag;
  if (!bag.imu_calib.empty()) throw ConfigError("--imu " + bag.imu_calib + ": only with --calib camchain.yaml");
  const io::LayoutCalibrationFiles files = io::FindLayoutCalibration(path, layout);
  BagSourceOptions out = bag;
  out.calib = files.camchain;
  out.imu_calib = files.imu;
  return out;
}

// UZH-FPV: calibration from --calib or the folder's camchain*.yaml + imu*.yaml, which it needs.
io::EurocDataset OpenUzhfpv(const std::string& path, const BagSourceOptions& bag) {
  namespace fs = std::filesystem;
  const BagSourceOptions calib = LayoutCalibration(path, io::DatasetLayout::kUzhfpv, bag);
  if (calib.calib.empty())
    throw ConfigError(path + ": a UZH-FPV sequence carries no calibration: pass --calib camchain.yaml --imu imu.yaml "
                      "(Kalibr's files of its calibration download), or put them into the folder");
  BagRigDescription rig;
  rig.bag_path = path;
  rig.num_cameras = fs::is_regular_file(fs::path(path) / "right_images.txt") ? 2 : 1;
  rig.has_imu = true;
  return io::OpenUzhfpvDataset(path, ExternalCalibration(rig, calib));
}

}  // namespace

io::EurocDataset OpenImageDataset(const std::string& path) { return OpenImageDataset(path, BagSourceOptions{}); }

io::EurocDataset OpenImageDataset(const std::string& path, const BagSourceOptions& bag) {
  namespace fs = std::filesystem;
  if (!fs::exists(path)) throw DataError(path + ": dataset not found");
  const io::DatasetLayout layout = io::DetectDatasetLayout(path);
  if (layout == io::DatasetLayout::kUzhfpv) return OpenUzhfpv(path, bag);
  fs::path mav0 = fs::path(path) / "mav0";
  if (!fs::is_directory(mav0)) mav0 = fs::path(path);
  if (layout == io::DatasetLayout::kTumvi) {
    // TUM-VI: --calib, else its dso/camchain.yaml + dso/imu_config.yaml, else sensor.yaml files.
    const BagSourceOptions calib = LayoutCalibration(path, layout, bag);
    if (!calib.calib.empty()) return io::EurocDataset::Open(path, ExternalCalibration(AslRig(mav0), calib));
  }
  if (!bag.calib.empty()) return io::EurocDataset::Open(path, ExternalCalibration(AslRig(mav0), bag));
  if (!bag.imu_calib.empty()) throw ConfigError("--imu " + bag.imu_calib + ": only with --calib camchain.yaml");
  return io::EurocDataset::Open(path);
}

bool EurocFrameSource::Next(FrameInput* out) {
  if (next_ >= dataset_.frames().size()) return false;
  const io::StereoFrameRef& ref = dataset_.frames()[next_];
  const Timestamp prev = next_ == 0 ? -1 : dataset_.frames()[next_ - 1].t;
  ++next_;
  *out = FrameInput();
  out->t = ref.t;
  out->has_images = true;
  if (dataset_.has_imu()) // One sample past the frame lets the interval end be interpolated; overlaps are dropped downstream.
    out->imu = dataset_.ImuBetween(prev < 0 ? ref.t - kFirstFrameImuLead - 1 : prev, ref.t + kImuPastFrame);
  const bool both = dataset_.LoadImages(ref, &out->left, &out->right, &image_diag_);
  if (out->left.empty()) {
    spdlog::warn("frame {}: image unreadable, frame skipped", ref.t);
    out->skip = true;
  } else if (!both) {
    // Lose as little as possible: a readable left image still gives a (mono) frame.
    spdlog::warn("frame {}: right image unreadable, frame used as mono", ref.t);
    out->right.release();
  }
  return true;
}

FeatureFrameSource::FeatureFrameSource(std::vector<FeatureFrame> frames, ImuSamples imu,
                                       std::vector<CameraCalibration> cameras, ImuNoise noise)
    : frames_(std::move(frames)), imu_(std::move(imu)), cameras_(std::move(cameras)), noise_(noise) {}

bool FeatureFrameSource::Next(FrameInput* out) {
  if (next_ >= frames_.size()) return false;
  const Timestamp prev = next_ == 0 ? -1 : frames_[next_ - 1].t;
  *out = FrameInput();
  out->t = frames_[next_].t;
  out->features = frames_[next_];
  out->imu = ImuForFrame(imu_, prev, out->t, &imu_next_);
  ++next_;
  return true;
}

std::unique_ptr<FrameSource> OpenFrameSource(const std::string& path) { return OpenFrameSource(path, BagSourceOptions{}); }

std::unique_ptr<FrameSource> OpenFrameSource(const std::string& path, const BagSourceOptions& bag) {
  namespace fs = std::filesystem;
  if (io::IsRosbagPath(path)) {
    if (!fs::is_regular_file(path)) throw DataError(path + ": bag file not found");
    return std::make_unique<BagFrameSource>(path, bag);
  }
  if (io::IsRosbag2Path(path)) return std::make_unique<BagFrameSource>(path, bag);
  if (fs::is_regular_file(path) && fs::path(path).extension() == ".csv") {
    io::FeatureTrackLog log = io::ReadFeatureTrackCsv(path);
    CameraCalibration cam;
    cam.camera = Camera(log.intrinsics);
    cam.T_B_C = log.T_B_C;
    // Continuous noise densities of the EuRoC ADIS16448 (the log stores filter tunings only).
    return std::make_unique<FeatureFrameSource>(std::move(log.frames), std::move(log.imu),
                                                std::vector<CameraCalibration>{cam}, ImuNoise{});
  }
  if (!fs::exists(path)) throw DataError(path + ": dataset not found");
  if (io::DetectDatasetLayout(path) == io::DatasetLayout::kFeatureSim) {
    // Feature-level simulation: calibration + IMU from the EuRoC layout, features instead of images.
    fs::path mav0 = fs::path(path) / "mav0";
    if (!fs::is_directory(mav0)) mav0 = fs::path(path);
    io::EurocReadOptions ro;
    ro.images_required = false;
    ro.read_ground_truth = false;
    io::EurocDataset ds = io::EurocDataset::Open(path, ro);
    const std::string csv = (mav0 / "features0" / "data.csv").string();
    Diagnostics diag;
    std::vector<FeatureFrame> frames = io::ReadSimFeatureCsv(csv, &diag);
    if (frames.empty()) throw DataError(csv + ": no usable feature rows");
    return std::make_unique<FeatureFrameSource>(std::move(frames), ds.imu(), ds.cameras(), ds.imu_noise());
  }
  return std::make_unique<EurocFrameSource>(OpenImageDataset(path, bag));
}

}  // namespace dkvins::pipeline
