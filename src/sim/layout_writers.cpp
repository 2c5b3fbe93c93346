#include "sim/layout_writers.h"

#include <cstdio>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "io/rosbag/bag_writer.h"
#include "io/rosbag/ros_messages.h"
#include "sim/euroc_format.h"
#include "sim/kalibr_format.h"

namespace dkvins::sim {
namespace fs = std::filesystem;
namespace {

void WriteText(const fs::path& path, const std::string& text) { WriteTextFile(path.string(), text); }
std::string Num(double v) { return FormatNumber(v); }

// Seconds with 9 decimals: the exact nanosecond stamp.
std::string Seconds(Timestamp t) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%lld.%09lld", static_cast<long long>(t / 1000000000),
                static_cast<long long>(t % 1000000000));
  return buf;
}

std::string CameraComment(const SimOptions& o) { return "dkvins simulated stereo, camera model " + ToString(o.camera); }

// TUM-VI's mocap0/data.csv: t [ns], p, q (w, x, y, z) of the IMU in the world.
void WriteMocapCsv(const fs::path& path, const std::vector<GroundTruthState>& gt) {
  std::string s = "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
  for (const GroundTruthState& g : gt) {
    Quat q = g.T_W_B.so3();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    s += std::to_string(g.t);
    for (int i = 0; i < 3; ++i) s += "," + Num(g.T_W_B.t()(i));
    s += "," + Num(q.w()) + "," + Num(q.x()) + "," + Num(q.y()) + "," + Num(q.z()) + "\n";
  }
  WriteText(path, s);
}

void WriteUzhImageList(const fs::path& path, const std::vector<Timestamp>& stamps, int cam) {
  std::string s = "# id timestamp image_name\n";
  for (size_t k = 0; k < stamps.size(); ++k)
    s += std::to_string(k) + " " + Seconds(stamps[k]) + " img/image_" + std::to_string(cam) + "_" + std::to_string(k) + ".png\n";
  WriteText(path, s);
}

void WriteUzhImu(const fs::path& path, const ImuSamples& imu) {
  std::string s = "# id timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z\n";
  for (size_t k = 0; k < imu.size(); ++k) {
    s += std::to_string(k) + " " + Seconds(imu[k].t);
    for (int i = 0; i < 3; ++i) s += " " + Num(imu[k].gyro(i));
    for (int i = 0; i < 3; ++i) s += " " + Num(imu[k].accel(i));
    s += "\n";
  }
  WriteText(path, s);
}

void WriteUzhGroundTruth(const fs::path& path, const std::vector<GroundTruthState>& gt) {
  std::string s = "# id timestamp tx ty tz qx qy qz qw\n";
  for (size_t k = 0; k < gt.size(); ++k) {
    const Quat q = gt[k].T_W_B.so3();
    s += std::to_string(k) + " " + Seconds(gt[k].t);
    for (int i = 0; i < 3; ++i) s += " " + Num(gt[k].T_W_B.t()(i));
    s += " " + Num(q.x()) + " " + Num(q.y()) + " " + Num(q.z()) + " " + Num(q.w()) + "\n";
  }
  WriteText(path, s);
}

}  // namespace

SimLayout ParseSimLayout(const std::string& name) {
  if (name == "euroc") return SimLayout::kEuroc;
  if (name == "tumvi") return SimLayout::kTumvi;
  if (name == "uzhfpv") return SimLayout::kUzhfpv;
  if (name == "rosbag") return SimLayout::kRosbag;
  throw ConfigError("--layout '" + name + "': expected euroc, tumvi, uzhfpv or rosbag");
}

std::string ToString(SimLayout layout) {
  switch (layout) {
    case SimLayout::kEuroc: return "euroc";
    case SimLayout::kTumvi: return "tumvi";
    case SimLayout::kUzhfpv: return "uzhfpv";
    case SimLayout::kRosbag: return "rosbag";
  }
  return "euroc";
}

std::vector<std::string> LayoutEntries(SimLayout layout) {
  switch (layout) {
    case SimLayout::kEuroc: return {"mav0"};
    case SimLayout::kTumvi: return {"mav0", "dso"};
    case SimLayout::kUzhfpv:
      return {"img", "left_images.txt", "right_images.txt", "imu.txt", "groundtruth.txt", "camchain-imucam-sim.yaml",
              "imu-sim.yaml"};
    case SimLayout::kRosbag: return {"sim.bag", "camchain.yaml", "imu.yaml", "groundtruth.csv"};
  }
  return {};
}

WriteSummary WriteTumviSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop) {
  if (const std::string e = o.Check(); !e.empty()) throw ConfigError("simulator options: " + e);
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path out(out_dir), mav = out / "mav0";
  MakeDirs(out, {"mav0/cam0/data", "mav0/cam1/data", "mav0/imu0", "mav0/mocap0", "dso"});
  const MotionModel motion(o);
  const SimulatedSignals s = SimulateSignals(o, motion);
  WriteKalibrCamchain((out / "dso/camchain.yaml").string(), s.cams, CameraComment(o) + " (TUM-VI layout)");
  WriteKalibrImu((out / "dso/imu_config.yaml").string(), s.imu_noise, false, "dkvins simulated IMU");
  WriteImuCsv((mav / "imu0/data.csv").string(), s.imu);
  WriteMocapCsv(mav / "mocap0/data.csv", s.gt);
  WriteCameraCsv((mav / "cam0/data.csv").string(), s.written);
  WriteCameraCsv((mav / "cam1/data.csv").string(), s.written);
  const RenderResult r = RenderImages(o, motion, s, [&](int c, int k) {
    return (mav / (c == 0 ? "cam0/data" : "cam1/data") / (std::to_string(s.written[static_cast<size_t>(k)]) + ".png")).string();
  }, true, stop);
  return FinishSummary(r, s, t_start);
}

WriteSummary WriteUzhfpvSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop) {
  if (const std::string e = o.Check(); !e.empty()) throw ConfigError("simulator options: " + e);
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path out(out_dir);
  MakeDirs(out, {"img"});
  const MotionModel motion(o);
  const SimulatedSignals s = SimulateSignals(o, motion);
  WriteKalibrCamchain((out / "camchain-imucam-sim.yaml").string(), s.cams, CameraComment(o) + " (UZH-FPV layout)");
  WriteKalibrImu((out / "imu-sim.yaml").string(), s.imu_noise, true, "dkvins simulated IMU");
  WriteUzhImageList(out / "left_images.txt", s.written, 0);
  WriteUzhImageList(out / "right_images.txt", s.written, 1);
  WriteUzhImu(out / "imu.txt", s.imu);
  WriteUzhGroundTruth(out / "groundtruth.txt", s.gt);
  const RenderResult r = RenderImages(o, motion, s, [&](int c, int k) {
    return (out / "img" / ("image_" + std::to_string(c) + "_" + std::to_string(k) + ".png")).string();
  }, false, stop);
  return FinishSummary(r, s, t_start);
}

WriteSummary WriteRosbagSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop) {
  if (const std::string e = o.Check(); !e.empty()) throw ConfigError("simulator options: " + e);
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path out(out_dir), render = out / "render.tmp";
  MakeDirs(out, {"render.tmp"});
  const MotionModel motion(o);
  const SimulatedSignals s = SimulateSignals(o, motion);
  WriteKalibrCamchain((out / "camchain.yaml").string(), s.cams, CameraComment(o) + " (rosbag layout)");
  WriteKalibrImu((out / "imu.yaml").string(), s.imu_noise, true, "dkvins simulated IMU");
  WriteGroundTruthCsv((out / "groundtruth.csv").string(), s.gt);
  // Rendered as PNGs first (the renderer's threads write files), then streamed into the bag in time order.
  auto png = [&](int c, int k) { return (render / ("c" + std::to_string(c) + "_" + std::to_string(k) + ".png")).string(); };
  const RenderResult r = RenderImages(o, motion, s, png, false, stop);
  if (!r.interrupted) {
    io::BagWriter bag((out / "sim.bag").string());
    const std::string image_md5 = io::RosMd5ForType(io::kRosImageType), imu_md5 = io::RosMd5ForType(io::kRosImuType);
    const uint32_t cams[2] = {
        bag.AddConnection("/cam0/image_raw", io::kRosImageType, image_md5, io::RosMessageDefinition(io::kRosImageType)),
        bag.AddConnection("/cam1/image_raw", io::kRosImageType, image_md5, io::RosMessageDefinition(io::kRosImageType))};
    const uint32_t imu = bag.AddConnection("/imu0", io::kRosImuType, imu_md5, io::RosMessageDefinition(io::kRosImuType));
    size_t i = 0;
    for (int k = 0; k < r.frames; ++k) {
      const Timestamp t = s.written[static_cast<size_t>(k)];
      for (; i < s.imu.size() && s.imu[i].t <= t; ++i) bag.Write(imu, s.imu[i].t, io::SerializeRosImu(s.imu[i], "imu0", static_cast<uint32_t>(i)));
      for (int c = 0; c < 2; ++c) {
        const cv::Mat grey = cv::imread(png(c, k), cv::IMREAD_GRAYSCALE);
        if (grey.empty()) throw DataError("dkvins sim: cannot read back the rendered " + png(c, k));
        bag.Write(cams[c], t, io::SerializeRosMono8Image(t, "cam" + std::to_string(c), static_cast<uint32_t>(k), grey));
      }
    }
    for (; i < s.imu.size(); ++i) bag.Write(imu, s.imu[i].t, io::SerializeRosImu(s.imu[i], "imu0", static_cast<uint32_t>(i)));
    bag.Close();
  }
  fs::remove_all(render);
  return FinishSummary(r, s, t_start);
}

WriteSummary WriteSimSequence(const SimOptions& o, SimLayout layout, const std::string& out_dir, const StopToken* stop) {
  switch (layout) {
    case SimLayout::kRosbag: return WriteRosbagSequence(o, out_dir, stop);
    case SimLayout::kTumvi: return WriteTumviSequence(o, out_dir, stop);
    case SimLayout::kUzhfpv: return WriteUzhfpvSequence(o, out_dir, stop);
    case SimLayout::kEuroc: break;
  }
  return WriteEurocSequence(o, out_dir, stop);
}

}  // namespace dkvins::sim
