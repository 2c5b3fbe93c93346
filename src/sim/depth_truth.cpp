#include "sim/depth_truth.h"

namespace dkvins::sim {

std::vector<double> TrueDepth(const Scene& scene, const PinholeIntrinsics& k, const SE3& T_W_C) {
  std::vector<double> depth(static_cast<size_t>(k.width) * k.height, 0.0);
  const Mat3 R = T_W_C.so3().toRotationMatrix();
  const Vec3 o = T_W_C.t();
  for (int y = 0; y < k.height; ++y)
    for (int x = 0; x < k.width; ++x) {
      const Vec3 ray_C((x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0);  // z = 1: depth = t / |ray|
      const double norm = ray_C.norm();
      RayHit hit;
      if (scene.Raycast(o, R * ray_C / norm, &hit)) depth[static_cast<size_t>(y) * k.width + x] = hit.t / norm;
    }
  return depth;
}

}  // namespace dkvins::sim
