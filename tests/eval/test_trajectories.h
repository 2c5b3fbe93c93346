// Synthetic trajectories for the eval tests.
#pragma once
#include <cmath>
#include <random>

#include "core/trajectory.h"

namespace dkvins::eval::test {

// A smooth 3D path with varying orientation, n poses at 20 Hz starting at t0.
inline Trajectory Lissajous(int n, Timestamp t0 = 1000000000, Timestamp dt = 50000000) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const double s = 0.05 * i;
    const Vec3 p(2.0 * std::sin(s), 1.5 * std::sin(2 * s + 0.3), 0.5 * std::cos(0.7 * s));
    const Vec3 phi(0.2 * std::sin(s), 0.1 * std::cos(1.3 * s), s);
    t.push_back({t0 + i * dt, SE3(so3::ExpQuat(phi), p)});
  }
  return t;
}

}  // namespace dkvins::eval::test
