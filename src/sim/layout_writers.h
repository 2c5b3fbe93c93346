// The simulated sequence in the folder layouts dkvins reads (`dkvins sim --layout`):
//   euroc   OUT/mav0/...: EuRoC ASL with sensor.yaml files (sim/euroc_writer.h)
//   tumvi   OUT/mav0/{cam0,cam1}/{data.csv, data/<t>.png (16-bit, as TUM-VI's 512_16 release)},
//           mav0/imu0/data.csv, mav0/mocap0/data.csv (t, p, q: the IMU's pose), and the
//           calibration in OUT/dso/camchain.yaml + dso/imu_config.yaml (Kalibr), no sensor.yaml
//   uzhfpv  OUT/{left_images.txt, right_images.txt, imu.txt, groundtruth.txt} (id, seconds;
//           io/uzhfpv_dataset.h), OUT/img/image_{0,1}_<k>.png, and Kalibr's
//           OUT/camchain-imucam-sim.yaml + OUT/imu-sim.yaml (imu0: ...)
//   rosbag  OUT/sim.bag (ROS bag 2.0, io/rosbag/bag_writer.h: /cam0/image_raw and /cam1/image_raw
//           sensor_msgs/Image mono8, /imu0 sensor_msgs/Imu, EuRoC's topic names, in time order),
//           its calibration in OUT/camchain.yaml + OUT/imu.yaml (Kalibr: `dkvins run --dataset
//           OUT/sim.bag --calib OUT/camchain.yaml --imu OUT/imu.yaml`) and the ground truth in
//           OUT/groundtruth.csv (EuRoC's state_groundtruth_estimate0/data.csv format)
// Every layout holds the same images, IMU samples and ground truth for the same options.
#pragma once
#include <string>

#include "core/stop_token.h"
#include "sim/euroc_writer.h"
#include "sim/sim_options.h"

namespace dkvins::sim {

enum class SimLayout { kEuroc, kTumvi, kUzhfpv, kRosbag };
SimLayout ParseSimLayout(const std::string& name);  // throws ConfigError
std::string ToString(SimLayout layout);

// The top-level entries `layout` writes into OUT (what a staging folder moves into place).
std::vector<std::string> LayoutEntries(SimLayout layout);

WriteSummary WriteTumviSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop = nullptr);
WriteSummary WriteUzhfpvSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop = nullptr);
WriteSummary WriteRosbagSequence(const SimOptions& o, const std::string& out_dir, const StopToken* stop = nullptr);
WriteSummary WriteSimSequence(const SimOptions& o, SimLayout layout, const std::string& out_dir,
                              const StopToken* stop = nullptr);

}  // namespace dkvins::sim
