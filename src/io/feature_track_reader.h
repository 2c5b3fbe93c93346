// Reader for replay logs of pre-tracked features + IMU in one csv (the EqVIO/gtsam
// "processed" format, ../shared/data/euroc_v101_eqvio_30s/FORMAT.md):
//   row_type (meta | imu | vision_feature), t_abs [s], t_rel, seq, frame_idx, landmark_id,
//   gx gy gz, ax ay az, bgx.. baz (ignored), u_norm v_norm, key value.
// Columns are found by header name. A frame is a run of consecutive vision_feature rows with
// the same seq. Malformed rows are skipped with a warning "file:line: ..." in diagnostics.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "core/diagnostics.h"
#include "core/feature_frame.h"
#include "core/lie.h"
#include "core/measurements.h"

namespace dkvins::io {

struct FeatureTrackLog {
  ImuSamples imu;                    // strictly increasing t (ns, from t_abs)
  std::vector<FeatureFrame> frames;  // increasing t; features sorted by id
  // Pinhole intrinsics from meta camera_fx/fy/cx/cy (distortion none: the stored coordinates are
  // already undistorted). Width/height are not in the file: meta camera_width/camera_height if
  // present, else 752x480 (EuRoC).
  CameraIntrinsics intrinsics;
  SE3 T_B_C;  // from meta T_ci_*: camera pose in the IMU/body frame, p_B = T_B_C * p_C
  Timestamp t0 = 0;                          // meta t0_abs (0 if absent)
  std::map<std::string, std::string> meta;   // every meta key/value as written
  Diagnostics diagnostics;
  int NumObservations() const;
};

// Each TrackedFeature gets id = landmark_id, xy0 = (u_norm, v_norm), uv0 = (fx u + cx, fy v + cy)
// (the UNDISTORTED pinhole pixel; it can lie outside the image), has_right = false and
// track_length = number of frames the id has been seen in so far (this one included).
// Throws DataError (file and line) if the file cannot be read, a needed header column is missing,
// or the camera_* / T_ci_* meta keys are missing or invalid.
FeatureTrackLog ReadFeatureTrackCsv(const std::string& path);

}  // namespace dkvins::io
