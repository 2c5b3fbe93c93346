// Ray-casting renderer of a Scene through a distorted camera model.
//
// Per-pixel unit bearings are precomputed once per camera with Camera::Unproject (pixel
// centres at integer coordinates), so images are distorted exactly as the model says.
// Texture lookups are area-filtered (trilinear mip) with the pixel's footprint on the surface.
#pragma once
#include <cstdint>
#include <vector>

#include "camera/camera.h"
#include "core/lie.h"
#include "sim/scene.h"

namespace dkvins::sim {

class Renderer {
 public:
  Renderer(const Scene& scene, const Camera& camera);

  int width() const { return w_; }
  int height() const { return h_; }
  // Ideal grey levels (row-major, width*height) seen by a camera at T_W_C; 0 where the pixel
  // has no valid ray. *image is resized.
  void Render(const SE3& T_W_C, std::vector<float>* image) const;
  // Adds the render at T_W_C to *accum (same size) with weight w (for motion blur).
  void Accumulate(const SE3& T_W_C, float w, std::vector<float>* accum) const;
  // The same with row v seen from T_W_C_of_row[v] (height entries): a rolling shutter.
  void AccumulateRows(const std::vector<SE3>& T_W_C_of_row, float w, std::vector<float>* accum) const;

 private:
  void AccumulateRow(int v, const Mat3& R_W_C, const Vec3& p_W_C, float w, std::vector<float>* accum) const;
  const Scene& scene_;
  int w_, h_;
  std::vector<Vec3> bearing_;      // unit rays in the camera frame
  std::vector<float> pixel_angle_;  // angular size of the pixel (rad)
  std::vector<std::uint8_t> valid_;
};

// Sensor response: out = clamp(round(gain * ideal + noise)), noise ~ N(0, read^2 + shot * gain *
// ideal) grey levels. Noise is drawn from noise_seed alone, so the result does not depend on
// threading.
std::vector<std::uint8_t> ApplySensorModel(const std::vector<float>& ideal, double gain, double read_sigma,
                                           double shot_factor, std::uint64_t noise_seed);

}  // namespace dkvins::sim
