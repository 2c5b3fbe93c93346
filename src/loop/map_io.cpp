#include "loop/map_io.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/pose_block.h"
#include "core/error.h"
#include "loop/vocabulary_io.h"

namespace dkvins::loop {
namespace {

constexpr char kMagic[8] = {'D', 'K', 'V', 'M', 'A', 'P', '\0', '\1'};

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    s_.append(p, sizeof(T));
  }
  void PutPose(const SE3& T) {
    double b[7];
    PoseToBlock(T, b);
    for (double x : b) Put(x);
  }
  std::string& str() { return s_; }

 private:
  std::string s_;
};

class Reader {
 public:
  Reader(const std::string& s, size_t pos, const std::string& what) : s_(s), pos_(pos), what_(what) {}
  template <typename T>
  T Get() {
    Need(sizeof(T));
    T v;
    std::memcpy(&v, s_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  SE3 GetPose() {
    double b[7];
    for (double& x : b) x = Get<double>();
    const double n = std::sqrt(b[3] * b[3] + b[4] * b[4] + b[5] * b[5] + b[6] * b[6]);
    if (!(std::abs(n - 1.0) < 1e-6)) Fail("pose quaternion is not unit (norm " + std::to_string(n) + ")");
    return PoseFromBlock(b);
  }
  // Checks a count against the bytes left (each item takes at least min_bytes).
  std::uint64_t Count(std::uint64_t n, size_t min_bytes, const char* name) {
    if (n > (s_.size() - pos_) / std::max<size_t>(1, min_bytes)) Fail(std::string("absurd ") + name + " count " + std::to_string(n));
    return n;
  }
  void Need(size_t n) {
    if (pos_ + n > s_.size()) Fail("truncated at byte " + std::to_string(pos_));
  }
  [[noreturn]] void Fail(const std::string& m) const { throw DataError(what_ + ": " + m); }
  size_t pos() const { return pos_; }

 private:
  const std::string& s_;
  size_t pos_;
  std::string what_;
};

}  // namespace

std::string SerializeMap(const MapData& map) {
  Writer w;
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(map.descriptor_bits));
  w.Put<std::uint64_t>(map.keyframes.size());
  for (size_t i = 0; i < map.keyframes.size(); ++i) {
    const LoopKeyframe& k = map.keyframes[i];
    w.Put<std::int64_t>(k.t);
    w.PutPose(k.T_W_B_odom);
    w.PutPose(map.poses.at(i));
    w.Put<std::uint32_t>(static_cast<std::uint32_t>(k.uv.size()));
    for (size_t p = 0; p < k.uv.size(); ++p) {
      w.Put(k.uv[p].x()); w.Put(k.uv[p].y());
      w.Put(k.xy[p].x()); w.Put(k.xy[p].y());
      w.Put<std::uint8_t>(k.has_point[p]);
      for (int c = 0; c < 3; ++c) w.Put(k.p_B[p](c));
      for (int c = 0; c < map.descriptor_bits / 64; ++c) w.Put<std::uint64_t>(k.descriptors[p][c]);
    }
  }
  w.Put<std::uint64_t>(map.edges.size());
  for (const auto& e : map.edges) {
    w.Put<std::int32_t>(e.i);
    w.Put<std::int32_t>(e.j);
    w.Put<std::uint8_t>(e.loop);
    w.PutPose(e.T_i_j);
  }
  std::string out(kMagic, 8);
  Writer h;
  h.Put<std::uint32_t>(kMapFileVersion);
  h.Put<std::uint64_t>(w.str().size());
  h.Put<std::uint64_t>(Fnv1a64(w.str().data(), w.str().size()));
  return out + h.str() + w.str();
}

MapData DeserializeMap(const std::string& bytes, const std::string& what) {
  Reader r(bytes, 0, what);
  r.Need(8);
  if (std::memcmp(bytes.data(), kMagic, 8) != 0) r.Fail("not a dkvins map file (bad magic)");
  Reader h(bytes, 8, what);
  const auto version = h.Get<std::uint32_t>();
  if (version != kMapFileVersion)
    h.Fail("map file version " + std::to_string(version) + ", this build reads " + std::to_string(kMapFileVersion));
  const auto size = h.Get<std::uint64_t>();
  const auto sum = h.Get<std::uint64_t>();
  if (bytes.size() - h.pos() != size)
    h.Fail("payload is " + std::to_string(bytes.size() - h.pos()) + " bytes, header says " + std::to_string(size) +
           " (truncated?)");
  if (Fnv1a64(bytes.data() + h.pos(), size) != sum) h.Fail("checksum mismatch (corrupt file)");
  Reader p(bytes, h.pos(), what);
  MapData m;
  m.descriptor_bits = static_cast<int>(p.Get<std::uint32_t>());
  if (m.descriptor_bits <= 0 || m.descriptor_bits % 64 != 0 || m.descriptor_bits > 4096)
    p.Fail("bad descriptor size " + std::to_string(m.descriptor_bits) + " bits");
  const int words = m.descriptor_bits / 64;
  const auto n = p.Count(p.Get<std::uint64_t>(), 8 + 14 * 8 + 4, "keyframe");
  for (std::uint64_t i = 0; i < n; ++i) {
    LoopKeyframe k;
    k.id = static_cast<int>(i);
    k.segment = -1;
    k.t = p.Get<std::int64_t>();
    k.T_W_B_odom = p.GetPose();
    m.poses.push_back(p.GetPose());
    const auto np = p.Count(p.Get<std::uint32_t>(), 4 * 8 + 1 + 3 * 8 + words * 8, "point");
    k.descriptors = DescriptorSet(m.descriptor_bits);
    std::vector<std::uint64_t> d(words);
    for (std::uint64_t q = 0; q < np; ++q) {
      const double u = p.Get<double>(), v = p.Get<double>(), x = p.Get<double>(), y = p.Get<double>();
      k.uv.emplace_back(u, v);
      k.xy.emplace_back(x, y);
      k.has_point.push_back(p.Get<std::uint8_t>() != 0);
      Vec3 pb;
      for (int c = 0; c < 3; ++c) pb(c) = p.Get<double>();
      k.p_B.push_back(pb);
      for (auto& wd : d) wd = p.Get<std::uint64_t>();
      k.descriptors.Append(d.data());
    }
    if (i > 0 && k.t <= m.keyframes.back().t) p.Fail("keyframe " + std::to_string(i) + " is not after the previous one");
    m.keyframes.push_back(std::move(k));
  }
  const auto ne = p.Count(p.Get<std::uint64_t>(), 9 + 7 * 8, "edge");
  for (std::uint64_t i = 0; i < ne; ++i) {
    PoseGraphEdge e;
    e.i = p.Get<std::int32_t>();
    e.j = p.Get<std::int32_t>();
    e.loop = p.Get<std::uint8_t>() != 0;
    e.T_i_j = p.GetPose();
    if (e.i < 0 || e.j < 0 || e.i >= static_cast<int>(n) || e.j >= static_cast<int>(n))
      p.Fail("edge " + std::to_string(i) + " links unknown keyframes");
    m.edges.push_back(e);
  }
  return m;
}

void SaveMap(const MapData& map, const std::string& path) { WriteFileAtomically(path, SerializeMap(map)); }

MapData LoadMap(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw DataError(path + ": cannot open map file");
  std::stringstream ss;
  ss << f.rdbuf();
  return DeserializeMap(ss.str(), path);
}

}  // namespace dkvins::loop
