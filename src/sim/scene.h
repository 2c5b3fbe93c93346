// A textured indoor room for the simulator: an axis-aligned box seen from inside (walls,
// floor, ceiling) with textured axis-aligned boxes in it. All surfaces are axis-aligned
// rectangles ("faces"); each carries its own procedural texture.
#pragma once
#include <cstdint>
#include <random>
#include <vector>

#include "core/types.h"
#include "sim/texture.h"

namespace dkvins::sim {

struct Face {
  int axis = 0;          // normal axis (0 x, 1 y, 2 z)
  double offset = 0.0;   // plane: p[axis] = offset
  int sign = 1;          // outward normal (towards the viewer) = sign * e_axis
  Vec2 lo, hi;           // extent in the two other coordinates (u = p[(axis+1)%3], v = p[(axis+2)%3])
  int texture = -1;      // index into Scene::textures()
  Vec3 Normal() const;
  double Area() const { return (hi - lo).prod(); }
};

struct RayHit {
  double t = 0.0;  // distance along the (unit) direction
  int face = -1;
  Vec3 p = Vec3::Zero();
};

struct AlignedBox {
  Vec3 min, max;
};

class Scene {
 public:
  // Room [-3,3] x [-3,3] x [0,3] m with a few boxes near the walls and on the floor.
  static Scene MakeRoom(std::uint32_t seed, double texel_size_m = 0.005);
  // Same geometry, the room's six faces nearly uniform (background contrast 0.15, 1 % of the
  // shapes), the boxes textured as in MakeRoom: large untextured surfaces with a few structures.
  static Scene MakeLowTextureRoom(std::uint32_t seed, double texel_size_m = 0.005);
  // Same geometry with constant-valued faces (value = 40 + 20 * face index), for tests.
  static Scene MakeRoomConstant();

  // Nearest surface hit along o + t d (d unit), t > 1e-9. The origin must be inside the room.
  bool Raycast(const Vec3& o, const Vec3& d, RayHit* hit) const;
  // Texture value at a point on a face; footprint_m = size of a pixel on the surface (0: none).
  float Intensity(int face, const Vec3& p, double footprint_m = 0.0) const;
  // True if p (on or near a surface) is seen from o without occlusion.
  bool Visible(const Vec3& o, const Vec3& p, double tolerance_m = 1e-3) const;
  // Uniform random points on all faces (area-weighted), with their face index.
  void SamplePoints(int n, std::mt19937_64* rng, std::vector<Vec3>* points, std::vector<int>* faces) const;
  // True if p is inside the room and at least margin from every wall and box.
  bool IsFree(const Vec3& p, double margin) const;

  const std::vector<Face>& faces() const { return faces_; }
  const std::vector<AlignedBox>& boxes() const { return boxes_; }
  const AlignedBox& room() const { return room_; }
  const std::vector<Texture>& textures() const { return textures_; }
  double texel_size() const { return texel_; }

 private:
  static Scene MakeGeometry(double texel_size_m);
  static Scene MakeTextured(std::uint32_t seed, double texel_size_m, double wall_density, double wall_contrast);
  void AddFace(const Face& f) { faces_.push_back(f); }

  AlignedBox room_;
  std::vector<AlignedBox> boxes_;
  std::vector<Face> faces_;          // room faces first (6), then 6 per box
  std::vector<Texture> textures_;    // one per face
  double texel_ = 0.005;
};

}  // namespace dkvins::sim
