// Map file: round trip of keyframes, descriptors, 3D points and pose-graph edges; every kind of
// damage is a DataError naming the file.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "core/error.h"
#include "loop/map_io.h"
#include "support/test_paths.h"

namespace dkvins::loop {
namespace {

MapData MakeMap() {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint64_t> bits;
  std::normal_distribution<double> nd;
  MapData m;
  m.descriptor_bits = 256;
  for (int k = 0; k < 4; ++k) {
    LoopKeyframe kf;
    kf.id = k;
    kf.t = 1000 + 50 * k;
    kf.T_W_B_odom = SE3(so3::ExpQuat(Vec3(nd(rng), nd(rng), nd(rng))), Vec3(nd(rng), nd(rng), nd(rng)));
    kf.descriptors = DescriptorSet(256);
    for (int p = 0; p < 10 + k; ++p) {
      kf.uv.emplace_back(nd(rng) * 100, nd(rng) * 100);
      kf.xy.emplace_back(nd(rng), nd(rng));
      kf.has_point.push_back(p % 2);
      kf.p_B.emplace_back(nd(rng), nd(rng), 3 + nd(rng));
      std::uint64_t d[4] = {bits(rng), bits(rng), bits(rng), bits(rng)};
      kf.descriptors.Append(d);
    }
    m.poses.push_back(kf.T_W_B_odom * SE3(Quat::Identity(), Vec3(0.1 * k, 0, 0)));
    m.keyframes.push_back(kf);
  }
  PoseGraphEdge e;
  e.i = 0;
  e.j = 3;
  e.loop = true;
  e.T_i_j = SE3(so3::ExpQuat(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
  m.edges.push_back(e);
  return m;
}

TEST(MapIo, RoundTrip) {
  const MapData m = MakeMap();
  const auto path = (test::ScratchDir() / "map.bin").string();
  SaveMap(m, path);
  const MapData r = LoadMap(path);
  ASSERT_EQ(r.keyframes.size(), m.keyframes.size());
  EXPECT_EQ(r.descriptor_bits, 256);
  for (size_t k = 0; k < m.keyframes.size(); ++k) {
    const auto &a = m.keyframes[k], &b = r.keyframes[k];
    EXPECT_EQ(a.t, b.t);
    EXPECT_TRUE(a.descriptors == b.descriptors);
    EXPECT_EQ(a.has_point, b.has_point);
    ASSERT_EQ(a.p_B.size(), b.p_B.size());
    for (size_t p = 0; p < a.p_B.size(); ++p) {
      EXPECT_EQ(a.p_B[p], b.p_B[p]);
      EXPECT_EQ(a.uv[p], b.uv[p]);
      EXPECT_EQ(a.xy[p], b.xy[p]);
    }
    EXPECT_LT((a.T_W_B_odom.t() - b.T_W_B_odom.t()).norm(), 1e-15);
    EXPECT_LT((m.poses[k].so3().coeffs() - r.poses[k].so3().coeffs()).norm(), 1e-15);
  }
  ASSERT_EQ(r.edges.size(), 1u);
  EXPECT_TRUE(r.edges[0].loop);
  EXPECT_EQ(r.edges[0].j, 3);
  EXPECT_LT((r.edges[0].T_i_j.t() - Vec3(1, 2, 3)).norm(), 1e-15);
}

void ExpectDataError(const std::string& bytes, const std::string& needle) {
  try {
    DeserializeMap(bytes, "test.map");
    ADD_FAILURE() << "no error for " << needle;
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("test.map"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(MapIo, DamagedFilesAreDataErrors) {
  const std::string good = SerializeMap(MakeMap());
  ExpectDataError(good.substr(0, 5), "truncated");
  ExpectDataError("XXXXXXXX" + good.substr(8), "bad magic");
  ExpectDataError(good.substr(0, good.size() - 10), "truncated");
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x40;
  ExpectDataError(flipped, "checksum");
  std::string version = good;
  version[8] = 9;
  ExpectDataError(version, "version");
  EXPECT_THROW(LoadMap((test::ScratchDir() / "missing.map").string()), DataError);
}

}  // namespace
}  // namespace dkvins::loop
