#include "frontend/tracker.h"

#include "core/error.h"
#include "frontend/klt_tracker.h"

namespace dkvins {

Tracker::~Tracker() = default;

std::unique_ptr<Tracker> MakeTracker(const FrontendOptions& options, const CameraCalibration& cam0,
                                     const CameraCalibration* cam1) {
  const std::string err = options.Check();
  if (!err.empty()) throw ConfigError("frontend options: " + err);
  if (options.tracker == "klt") return std::make_unique<KltTracker>(options, cam0, cam1);
  throw ConfigError("frontend options: unknown tracker '" + options.tracker + "'");
}

}  // namespace dkvins
