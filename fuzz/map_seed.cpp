// Seed for fuzz_map: a small valid map (3 keyframes with points and descriptors, sequential and
// loop edges) saved to argv[1].
#include <iostream>
#include <random>

#include "loop/map_io.h"

int main(int argc, char** argv) {
  using namespace dkvins;
  if (argc != 2) {
    std::cerr << "usage: fuzz_map_seed OUT.map\n";
    return 2;
  }
  std::mt19937_64 rng(5);
  std::normal_distribution<double> nd;
  loop::MapData m;
  m.descriptor_bits = 256;
  for (int k = 0; k < 3; ++k) {
    loop::LoopKeyframe kf;
    kf.id = k;
    kf.t = 1000 + 50 * k;
    kf.T_W_B_odom = SE3(Quat::Identity(), Vec3(0.1 * k, 0, 0));
    kf.descriptors = loop::DescriptorSet(256);
    for (int p = 0; p < 4; ++p) {
      kf.uv.emplace_back(100 + 10 * p, 50);
      kf.xy.emplace_back(nd(rng), nd(rng));
      kf.has_point.push_back(p % 2);
      kf.p_B.emplace_back(nd(rng), nd(rng), 3.0);
      std::uint64_t d[4] = {rng(), rng(), rng(), rng()};
      kf.descriptors.Append(d);
    }
    m.poses.push_back(kf.T_W_B_odom);
    m.keyframes.push_back(std::move(kf));
  }
  m.edges.push_back({0, 1, SE3(Quat::Identity(), Vec3(0.1, 0, 0)), false});
  m.edges.push_back({0, 2, SE3(Quat::Identity(), Vec3(0.2, 0, 0)), true});
  loop::SaveMap(m, argv[1]);
  return 0;
}
