// The front-end interface: turns (stereo) images into tracked observations with stable ids.
// Implementations: KltTracker (klt_tracker.h); descriptor and learned trackers later.
#pragma once
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "camera/camera.h"
#include "core/feature_frame.h"
#include "core/time.h"
#include "core/types.h"
#include "frontend/feature_extractor.h"
#include "frontend/frontend_options.h"

namespace dkvins::frontend {

class Tracker {
 public:
  virtual ~Tracker();
  // Tracks features into a new image pair. left: 8-bit gray (or BGR, converted) cam0 image of
  // the calibrated size; right: cam1 image, or empty for mono / when stereo is off.
  // Bad images (empty left, wrong size or type) throw DataError. Not thread-safe: call from one
  // thread, in time order.
  virtual FeatureFrame Track(Timestamp t, const cv::Mat& left, const cv::Mat& right) = 0;
  virtual std::string name() const = 0;
  // Optional hint for the next Track() call only: rotation mapping points of the previous left
  // camera frame into the new one (p_Ck = R_Ck_Ckm1 p_Ckm1), e.g. from integrated gyro.
  // Trackers that cannot use it ignore it.
  virtual void SetPredictedRotation(const Mat3& R_Ck_Ckm1) {}
  // Drops all tracks (ids keep increasing, so old ids are never reused).
  virtual void Reset() = 0;
  // Keypoints and descriptors extracted from the last left image (tracked features at their
  // output positions), for reuse by loop closure; null for trackers that extract none (KLT).
  virtual std::shared_ptr<const ExtractedFeatures> LastLeftFeatures() const { return nullptr; }
};

// Builds the tracker named by options.tracker. cam1 may be null (mono); stereo matching runs
// only when options.stereo and cam1 != null. Throws ConfigError if options.Check() fails.
std::unique_ptr<Tracker> MakeTracker(const FrontendOptions& options, const CameraCalibration& cam0,
                                     const CameraCalibration* cam1);

}  // namespace dkvins::frontend
