#include "sim/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dkvins::sim {

Vec3 Face::Normal() const {
  Vec3 n = Vec3::Zero();
  n(axis) = sign;
  return n;
}

Scene Scene::MakeGeometry(double texel_size_m) {
  Scene s;
  s.texel_ = texel_size_m;
  s.room_ = {Vec3(-3, -3, 0), Vec3(3, 3, 3)};
  // Furniture near the walls and one low box in the middle: never on the flight volume
  // (|x| < 1.9, |y| < 1.7, 0.9 < z < 2.1, see motion_model.cpp).
  s.boxes_ = {
      {Vec3(2.2, -0.8, 0.0), Vec3(2.9, 0.4, 1.2)},    // cabinet at +x
      {Vec3(-2.9, 1.0, 0.0), Vec3(-2.3, 2.2, 1.8)},   // shelf at -x
      {Vec3(-1.0, 2.3, 0.0), Vec3(0.2, 2.9, 0.8)},    // low box at +y
      {Vec3(0.8, -2.9, 0.0), Vec3(1.6, -2.2, 2.2)},   // pillar at -y
      {Vec3(-0.5, -0.4, 0.0), Vec3(0.5, 0.4, 0.45)},  // low box in the middle
      {Vec3(2.3, 2.3, 0.0), Vec3(2.9, 2.9, 3.0)},     // corner column
  };
  auto add_box_faces = [&](const AlignedBox& b, bool inside) {
    for (int a = 0; a < 3; ++a) {
      const int ua = (a + 1) % 3, va = (a + 2) % 3;
      for (int side = 0; side < 2; ++side) {
        Face f;
        f.axis = a;
        f.offset = side == 0 ? b.min(a) : b.max(a);
        // Room: normals point into the room; boxes: out of the box.
        f.sign = inside ? (side == 0 ? 1 : -1) : (side == 0 ? -1 : 1);
        f.lo = Vec2(b.min(ua), b.min(va));
        f.hi = Vec2(b.max(ua), b.max(va));
        f.texture = static_cast<int>(s.faces_.size());
        s.AddFace(f);
      }
    }
  };
  add_box_faces(s.room_, true);
  for (const AlignedBox& b : s.boxes_) add_box_faces(b, false);
  return s;
}

Scene Scene::MakeTextured(std::uint32_t seed, double texel_size_m, double wall_density, double wall_contrast) {
  Scene s = MakeGeometry(texel_size_m);
  for (size_t i = 0; i < s.faces_.size(); ++i) {
    const Face& f = s.faces_[i];
    const int w = std::max(1, static_cast<int>(std::ceil((f.hi.x() - f.lo.x()) / texel_size_m)));
    const int h = std::max(1, static_cast<int>(std::ceil((f.hi.y() - f.lo.y()) / texel_size_m)));
    const bool wall = i < 6;  // the room's faces come first
    s.textures_.push_back(Texture::Procedural(w, h, texel_size_m,
                                              seed * 7919u + static_cast<std::uint32_t>(i) * 104729u + 1u,
                                              wall ? wall_density : 1.0, wall ? wall_contrast : 1.0));
  }
  return s;
}

Scene Scene::MakeRoom(std::uint32_t seed, double texel_size_m) { return MakeTextured(seed, texel_size_m, 1.0, 1.0); }

Scene Scene::MakeLowTextureRoom(std::uint32_t seed, double texel_size_m) {
  return MakeTextured(seed, texel_size_m, 0.01, 0.15);
}

Scene Scene::MakeRoomConstant() {
  Scene s = MakeGeometry(0.05);
  for (size_t i = 0; i < s.faces_.size(); ++i) s.textures_.push_back(Texture::Constant(4, 4, 40.0f + 20.0f * i));
  return s;
}

bool Scene::Raycast(const Vec3& o, const Vec3& d, RayHit* hit) const {
  // Division-free slabs: inv is +-inf on axes with d == 0 (handled below).
  const Vec3 inv(1.0 / d(0), 1.0 / d(1), 1.0 / d(2));
  // Exit through the room (seen from inside): the nearest wall plane in the direction of d.
  double best = std::numeric_limits<double>::infinity();
  int face = -1;
  for (int a = 0; a < 3; ++a) {
    if (d(a) > 0.0) {
      const double t = (room_.max(a) - o(a)) * inv(a);
      if (t < best) best = t, face = 2 * a + 1;
    } else if (d(a) < 0.0) {
      const double t = (room_.min(a) - o(a)) * inv(a);
      if (t < best) best = t, face = 2 * a;
    }
  }
  // Boxes: slab test; the entry face is the one of the axis giving the largest near distance.
  for (size_t b = 0; b < boxes_.size(); ++b) {
    const AlignedBox& box = boxes_[b];
    double tnear = -std::numeric_limits<double>::infinity(), tfar = best;
    int near_axis = -1;
    bool miss = false;
    for (int a = 0; a < 3; ++a) {
      if (d(a) == 0.0) {
        if (o(a) < box.min(a) || o(a) > box.max(a)) {
          miss = true;
          break;
        }
        continue;
      }
      double t1 = (box.min(a) - o(a)) * inv(a), t2 = (box.max(a) - o(a)) * inv(a);
      if (t1 > t2) std::swap(t1, t2);
      if (t1 > tnear) tnear = t1, near_axis = a;
      if (t2 < tfar) tfar = t2;
      if (tnear > tfar) {
        miss = true;
        break;
      }
    }
    if (miss || near_axis < 0 || tnear <= 1e-9 || tnear >= best) continue;
    best = tnear;
    face = 6 + 6 * static_cast<int>(b) + 2 * near_axis + (d(near_axis) < 0.0 ? 1 : 0);
  }
  if (face < 0 || !std::isfinite(best)) return false;
  hit->t = best;
  hit->face = face;
  hit->p = o + best * d;
  return true;
}

float Scene::Intensity(int face, const Vec3& p, double footprint_m) const {
  const Face& f = faces_[face];
  const double inv = 1.0 / texel_;
  const double x = (p((f.axis + 1) % 3) - f.lo.x()) * inv;
  const double y = (p((f.axis + 2) % 3) - f.lo.y()) * inv;
  return textures_[f.texture].Filtered(x, y, footprint_m * inv);
}

bool Scene::Visible(const Vec3& o, const Vec3& p, double tolerance_m) const {
  const Vec3 d = p - o;
  const double dist = d.norm();
  if (dist < 1e-9) return false;
  RayHit hit;
  if (!Raycast(o, d / dist, &hit)) return false;
  return hit.t >= dist - tolerance_m;
}

void Scene::SamplePoints(int n, std::mt19937_64* rng, std::vector<Vec3>* points, std::vector<int>* faces) const {
  std::vector<double> cum;
  double total = 0.0;
  for (const Face& f : faces_) cum.push_back(total += f.Area());
  std::uniform_real_distribution<double> U(0.0, 1.0);
  points->clear();
  faces->clear();
  for (int i = 0; i < n; ++i) {
    const double r = U(*rng) * total;
    const int fi = std::min(static_cast<int>(std::upper_bound(cum.begin(), cum.end(), r) - cum.begin()),
                            static_cast<int>(faces_.size()) - 1);
    const Face& f = faces_[fi];
    Vec3 p;
    p(f.axis) = f.offset;
    p((f.axis + 1) % 3) = f.lo.x() + U(*rng) * (f.hi.x() - f.lo.x());
    p((f.axis + 2) % 3) = f.lo.y() + U(*rng) * (f.hi.y() - f.lo.y());
    points->push_back(p);
    faces->push_back(fi);
  }
}

bool Scene::IsFree(const Vec3& p, double margin) const {
  for (int a = 0; a < 3; ++a)
    if (p(a) < room_.min(a) + margin || p(a) > room_.max(a) - margin) return false;
  for (const AlignedBox& b : boxes_) {
    bool inside = true;
    for (int a = 0; a < 3; ++a)
      if (p(a) < b.min(a) - margin || p(a) > b.max(a) + margin) inside = false;
    if (inside) return false;
  }
  return true;
}

}  // namespace dkvins::sim
