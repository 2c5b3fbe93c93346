// Reader for UZH-FPV drone-racing sequences (Delmerico et al., ICRA 2019; the folders of its
// "Snapdragon" downloads, e.g. indoor_forward_3_snapdragon_with_gt/):
//   left_images.txt, right_images.txt  `id timestamp image_name`   (image_name relative to the folder)
//   imu.txt                            `id timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z`
//   groundtruth.txt (optional)         `id timestamp tx ty tz qx qy qz qw`   (the IMU's pose in the world)
// whitespace separated, timestamps in seconds (decimal text, parsed exactly to ns), rad/s and
// m/s^2, '#' lines are comments. The `id` column is optional: a '#' header naming it, or a first
// row with one column more than the layout above without it, says it is there (both variants
// are in circulation). The sequences carry no calibration: it comes from Kalibr's
// camchain.yaml + imu.yaml (options.cameras, options.imu_noise, options.cam_time_shift_ns:
// t_imu = t_cam + timeshift_cam_imu).
//
// Damaged rows (wrong column count, text that is not a number, NaN, a missing image, stamps that
// do not increase) are dropped with a warning "file:line: ..." in diagnostics(); a missing
// left_images.txt / imu.txt or one without a usable row throws DataError naming the file.
#pragma once
#include <string>

#include "io/euroc_dataset.h"

namespace dkvins::io {

// options.cameras must hold cam0 (and cam1 for stereo); options.has_imu_noise the IMU's noise.
// Throws ConfigError (options) or DataError (files).
EurocDataset OpenUzhfpvDataset(const std::string& dir, const EurocReadOptions& options);

}  // namespace dkvins::io
