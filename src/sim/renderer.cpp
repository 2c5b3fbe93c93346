#include "sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace dkvins::sim {

Renderer::Renderer(const Scene& scene, const Camera& camera)
    : scene_(scene), w_(camera.width()), h_(camera.height()) {
  const size_t n = static_cast<size_t>(w_) * h_;
  bearing_.assign(n, Vec3::Zero());
  pixel_angle_.assign(n, 0.0f);
  valid_.assign(n, 0);
  for (int v = 0; v < h_; ++v)
    for (int u = 0; u < w_; ++u) {
      Vec3 b;
      const size_t i = static_cast<size_t>(v) * w_ + u;
      if (camera.Unproject(Vec2(u, v), &b) && std::isfinite(b.squaredNorm()) && b.squaredNorm() > 0.0) {
        bearing_[i] = b.normalized();
        valid_[i] = 1;
      }
    }
  // Angular pixel size from neighbouring bearings (largest of the two image directions).
  for (int v = 0; v < h_; ++v)
    for (int u = 0; u < w_; ++u) {
      const size_t i = static_cast<size_t>(v) * w_ + u;
      if (!valid_[i]) continue;
      double ang = 0.0;
      const int du = (u + 1 < w_) ? 1 : -1, dv = (v + 1 < h_) ? 1 : -1;
      const size_t iu = i + du, iv = i + static_cast<std::ptrdiff_t>(dv) * w_;
      if (valid_[iu]) ang = std::max(ang, (bearing_[iu] - bearing_[i]).norm());
      if (valid_[iv]) ang = std::max(ang, (bearing_[iv] - bearing_[i]).norm());
      pixel_angle_[i] = static_cast<float>(ang > 0.0 ? ang : 1.0 / camera.intrinsics().fx);
    }
}

void Renderer::Render(const SE3& T_W_C, std::vector<float>* image) const {
  image->assign(static_cast<size_t>(w_) * h_, 0.0f);
  Accumulate(T_W_C, 1.0f, image);
}

void Renderer::Accumulate(const SE3& T_W_C, float weight, std::vector<float>* accum) const {
  const Mat3 R = T_W_C.R();
  const Vec3 o = T_W_C.t();
  for (int v = 0; v < h_; ++v) AccumulateRow(v, R, o, weight, accum);
}

void Renderer::AccumulateRows(const std::vector<SE3>& T_W_C_of_row, float weight, std::vector<float>* accum) const {
  if (T_W_C_of_row.size() != static_cast<size_t>(h_))
    throw std::invalid_argument("Renderer::AccumulateRows: one pose per image row needed");
  for (int v = 0; v < h_; ++v) AccumulateRow(v, T_W_C_of_row[static_cast<size_t>(v)].R(), T_W_C_of_row[static_cast<size_t>(v)].t(), weight, accum);
}

void Renderer::AccumulateRow(int v, const Mat3& R, const Vec3& o, float weight, std::vector<float>* accum) const {
  const auto& faces = scene_.faces();
  const size_t end = static_cast<size_t>(v + 1) * w_;
  for (size_t i = static_cast<size_t>(v) * w_; i < end; ++i) {
    if (!valid_[i]) continue;
    const Vec3 d = R * bearing_[i];
    RayHit hit;
    if (!scene_.Raycast(o, d, &hit)) continue;
    const double cos_inc = std::max(std::abs(d(faces[hit.face].axis)), 0.25);
    const double footprint = hit.t * pixel_angle_[i] / cos_inc;
    (*accum)[i] += weight * scene_.Intensity(hit.face, hit.p, footprint);
  }
}

namespace {

// A fixed table of standard normal samples, indexed by a counter-based hash: deterministic,
// cheap, and independent of threading.
const std::vector<float>& NormalTable() {
  static const std::vector<float> table = [] {
    std::vector<float> t(1 << 16);
    std::mt19937_64 rng(12345);
    std::normal_distribution<double> N(0.0, 1.0);
    for (float& v : t) v = static_cast<float>(N(rng));
    return t;
  }();
  return table;
}

inline std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

std::vector<std::uint8_t> ApplySensorModel(const std::vector<float>& ideal, double gain, double read_sigma,
                                           double shot_factor, std::uint64_t noise_seed) {
  std::vector<std::uint8_t> out(ideal.size());
  const std::vector<float>& table = NormalTable();
  const bool noisy = read_sigma > 0.0 || shot_factor > 0.0;
  const double read2 = read_sigma * read_sigma;
  std::uint64_t state = SplitMix(noise_seed);
  for (size_t i = 0; i < ideal.size(); i += 4) {
    // One 64-bit hash gives four 16-bit table indices.
    const std::uint64_t h = noisy ? SplitMix(state + i) : 0;
    for (size_t j = 0; j < 4 && i + j < ideal.size(); ++j) {
      double v = gain * ideal[i + j];
      if (noisy) {
        const double z = table[(h >> (16 * j)) & 0xFFFF];
        v += (shot_factor > 0.0 ? std::sqrt(read2 + shot_factor * std::max(v, 0.0)) : read_sigma) * z;
      }
      out[i + j] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return out;
}

}  // namespace dkvins::sim
