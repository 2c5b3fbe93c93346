// EuRoC csv readers (imu0, cam0 data.csv, ground truth) through EurocDataset::Open on a folder
// with valid calibration: the first input byte picks the file, the rest is its content.
// Accepted data must satisfy the documented invariants (finite, strictly increasing stamps).
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "core/error.h"
#include "fuzz_files.h"
#include "io/euroc_dataset.h"
#include "io/sensor_yaml.h"

namespace {
using namespace dkvins;

std::string Root() {
  static const std::string root = [] {
    const std::string cam = fuzz::ScratchPath("seq/mav0/cam0/sensor.yaml");
    CameraCalibration c;
    c.camera = Camera(CameraIntrinsics{});
    c.rate_hz = 20;
    fuzz::WriteFile(cam, io::CameraSensorYamlString(c));
    fuzz::ScratchPath("seq/mav0/cam0/data/x");
    fuzz::WriteFile(fuzz::ScratchPath("seq/mav0/cam0/data/1.png"), "not a png");
    io::ImuCalibration imu;
    fuzz::WriteFile(fuzz::ScratchPath("seq/mav0/imu0/sensor.yaml"), io::ImuSensorYamlString(imu));
    fuzz::ScratchPath("seq/mav0/state_groundtruth_estimate0/x");
    return fuzz::ScratchPath("seq");
  }();
  return root;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string root = Root();
  const std::string cam_ok = "#t,f\n1,1.png\n", imu_ok = "#t,w,a\n1,0,0,0,0,0,9.8\n", gt_ok = "";
  const int which = data[0] % 3;
  const std::string content(reinterpret_cast<const char*>(data + 1), size - 1);
  fuzz::WriteFile(root + "/mav0/cam0/data.csv", which == 0 ? content : cam_ok);
  fuzz::WriteFile(root + "/mav0/imu0/data.csv", which == 1 ? content : imu_ok);
  fuzz::WriteFile(root + "/mav0/state_groundtruth_estimate0/data.csv", which == 2 ? content : gt_ok);
  try {
    const io::EurocDataset ds = io::EurocDataset::Open(root);
    for (size_t i = 1; i < ds.imu().size(); ++i)
      if (ds.imu()[i].t <= ds.imu()[i - 1].t) __builtin_trap();
    for (const auto& s : ds.imu())
      if (!s.gyro.allFinite() || !s.accel.allFinite()) __builtin_trap();
    for (size_t i = 1; i < ds.frames().size(); ++i)
      if (ds.frames()[i].t <= ds.frames()[i - 1].t) __builtin_trap();
    for (const auto& g : ds.ground_truth())
      if (!g.T_W_B.t().allFinite() || !g.v_W.allFinite()) __builtin_trap();
    if (!ds.frames().empty()) (void)ds.ImuBetween(ds.frames().front().t - 5, ds.frames().back().t + 5);
  } catch (const Error&) {
  }
  return 0;
}
