// Writers for the EuRoC ASL folder layout (sensor.yaml and data.csv files), byte-for-byte in
// the format of the published dataset (mav0/<sensor>/sensor.yaml, data.csv).
// All throw DataError naming the file when it cannot be written.
#pragma once
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/measurements.h"

namespace dkvins::sim {

// The text as the whole file; DataError naming it when it cannot be written.
void WriteTextFile(const std::string& path, const std::string& text);
// "%.<digits>g" without "-0" (17 digits: the double round-trips exactly).
std::string FormatNumber(double v, int digits = 17);

void WriteCameraSensorYaml(const std::string& path, const CameraCalibration& cam, const std::string& comment);
void WriteImuSensorYaml(const std::string& path, const ImuNoise& noise, const std::string& comment);
void WriteGroundTruthSensorYaml(const std::string& path);
void WriteBodyYaml(const std::string& path);
// "#timestamp [ns],filename" then "<t>,<t>.png".
void WriteCameraCsv(const std::string& path, const std::vector<Timestamp>& stamps);
// "#timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_z [m s^-2]".
void WriteImuCsv(const std::string& path, const ImuSamples& imu);
// ASL 17 columns: t, p (3), q (w x y z), v (3), b_w (3), b_a (3).
void WriteGroundTruthCsv(const std::string& path, const std::vector<GroundTruthState>& gt);
// T as "T_BS:" with cols/rows/data (row-major), as in EuRoC.
std::string FormatTBS(const Mat4& T);

}  // namespace dkvins::sim
