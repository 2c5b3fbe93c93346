// The simulator's stereo rigs, one per camera model (`dkvins sim --camera`):
//   radtan  EuRoC's VI-Sensor: 752x480 pinhole + radial-tangential (sim/euroc_calibration.h)
//   kb4     TUM-VI's 512x512 fisheye, equidistant (Kannala-Brandt) as in its Kalibr camchain
//   ds      TUM-VI's 512x512 fisheye, double sphere as Basalt calibrated it
//   eucm    TUM-VI's 512x512 fisheye, extended unified as Basalt calibrated it
// The fisheye cameras sit where EuRoC's do on the body (EuRoC's T_B_C, 11 cm baseline), so runs
// of one trajectory differ only in the lens; their intrinsics are TUM-VI's (about 190 deg
// diagonal field of view). Values: ../shared/data/calibrations (TUM-VI Kalibr and Basalt files).
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"

namespace dkvins::sim {

enum class SimCamera { kRadtan, kKannalaBrandt, kDoubleSphere, kExtendedUnified };
SimCamera ParseSimCamera(const std::string& name);  // throws ConfigError
std::string ToString(SimCamera camera);

std::vector<CameraCalibration> SimStereoRig(SimCamera camera);  // {cam0, cam1}

}  // namespace dkvins::sim
