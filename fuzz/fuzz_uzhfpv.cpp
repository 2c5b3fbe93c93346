// UZH-FPV tables (left_images.txt, right_images.txt, imu.txt, groundtruth.txt) through
// OpenUzhfpvDataset on a folder with two images: the first input byte picks the file, the rest is
// its content. Accepted data must satisfy the documented invariants (finite, strictly increasing stamps).
#include <cstddef>
#include <cstdint>

#include "core/error.h"
#include "fuzz_files.h"
#include "io/uzhfpv_dataset.h"

namespace {
using namespace dkvins;

std::string Root() {
  static const std::string root = [] {
    fuzz::WriteFile(fuzz::ScratchPath("uzh/img/image_0_0.png"), "not a png");
    fuzz::WriteFile(fuzz::ScratchPath("uzh/img/image_1_0.png"), "not a png");
    return fuzz::ScratchPath("uzh");
  }();
  return root;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string root = Root();
  const char* files[4] = {"left_images.txt", "right_images.txt", "imu.txt", "groundtruth.txt"};
  const std::string ok[4] = {"# id timestamp image_name\n0 1.0 img/image_0_0.png\n",
                             "# id timestamp image_name\n0 1.0 img/image_1_0.png\n",
                             "0 0.99 0 0 0 0 0 9.8\n1 1.01 0 0 0 0 0 9.8\n", "0 1.0 0 0 0 0 0 0 1\n"};
  const int which = data[0] % 4;
  const std::string content(reinterpret_cast<const char*>(data + 1), size - 1);
  for (int i = 0; i < 4; ++i) fuzz::WriteFile(root + "/" + files[i], i == which ? content : ok[i]);
  io::EurocReadOptions o;
  o.cameras = {CameraCalibration{}, CameraCalibration{}};
  o.has_imu_noise = true;
  try {
    const io::EurocDataset ds = io::OpenUzhfpvDataset(root, o);
    for (size_t i = 1; i < ds.imu().size(); ++i)
      if (ds.imu()[i].t <= ds.imu()[i - 1].t) __builtin_trap();
    for (const auto& s : ds.imu())
      if (!s.gyro.allFinite() || !s.accel.allFinite()) __builtin_trap();
    for (size_t i = 1; i < ds.frames().size(); ++i)
      if (ds.frames()[i].t <= ds.frames()[i - 1].t) __builtin_trap();
    for (size_t i = 1; i < ds.ground_truth().size(); ++i)
      if (ds.ground_truth()[i].t <= ds.ground_truth()[i - 1].t || !ds.ground_truth()[i].T_W_B.t().allFinite())
        __builtin_trap();
  } catch (const Error&) {
  }
  return 0;
}
