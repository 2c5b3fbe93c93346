// Inertial navigation state of the body (IMU) frame: the quantities IMU preintegration relates.
#pragma once
#include "core/lie.h"
#include "core/types.h"

namespace dkvins::imu {

struct NavState {
  SE3 T_W_B;                   // body in world
  Vec3 v_W = Vec3::Zero();     // body velocity in world
  Vec3 bg = Vec3::Zero();      // gyroscope bias (rad/s)
  Vec3 ba = Vec3::Zero();      // accelerometer bias (m/s^2)
};

}  // namespace dkvins::imu
