// A camera view for rendering: the camera's pose T_C_W (world -> camera) and its model.
// Pixels follow camera/camera.h: integer coordinates at pixel centres, camera looks along +z.
#pragma once
#include <array>

#include "camera/camera.h"
#include "core/lie.h"
#include "core/types.h"

namespace dkvins::map {

struct Pinhole {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};

struct View {
  Pinhole pinhole;                  // used when camera == nullptr
  const Camera* camera = nullptr;   // any dkvins camera model (distorted images), not owned
  SE3 T_C_W;
  int width() const { return camera ? camera->width() : pinhole.width; }
  int height() const { return camera ? camera->height() : pinhole.height; }
};

// Projection of a point in the camera frame: pixel uv, J = d uv / d p_C and the derivatives of
// J with respect to p_C's components (dJ[k] = d J / d p_C[k]), which the covariance gradient
// needs. Pinhole: closed form. Other models: uv and J from Camera::Project, dJ by central
// differences of Camera::Project's analytic J. False when the point does not project.
bool ProjectPoint(const View& view, const Vec3& p_C, Vec2* uv, Mat23* J, std::array<Mat23, 3>* dJ);

}  // namespace dkvins::map
