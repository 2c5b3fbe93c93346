#include "sim/imu_synth.h"

#include <cmath>
#include <random>

namespace dkvins::sim {

std::vector<Timestamp> SampleTimes(Timestamp start_time, double duration_s, double rate_hz) {
  const Timestamp period = std::llround(1e9 / rate_hz);
  const Timestamp span = FromSeconds(duration_s);
  std::vector<Timestamp> out;
  for (Timestamp k = 0; k * period <= span; ++k) out.push_back(start_time + k * period);
  return out;
}

ImuSamples SynthesizeImu(const MotionModel& motion, const SimOptions& o, std::vector<GroundTruthState>* gt) {
  const std::vector<Timestamp> times = SampleTimes(o.start_time, o.duration_s, o.imu_rate_hz);
  std::mt19937_64 rng(static_cast<std::uint64_t>(o.seed) * 0x9E3779B97F4A7C15ull + 0x1111);
  std::normal_distribution<double> N(0.0, 1.0);
  auto randn3 = [&] {
    const double a = N(rng), b = N(rng), c = N(rng);
    return Vec3(a, b, c);
  };
  const ImuNoise& nm = o.imu_noise_model;
  const double dt = 1.0 / o.imu_rate_hz;
  const double sg = nm.gyro_noise_density * std::sqrt(o.imu_rate_hz);
  const double sa = nm.accel_noise_density * std::sqrt(o.imu_rate_hz);
  const double rg = nm.gyro_random_walk * std::sqrt(dt);
  const double ra = nm.accel_random_walk * std::sqrt(dt);
  Vec3 bg = Vec3::Zero(), ba = Vec3::Zero();
  if (o.imu_bias) {
    bg = o.initial_gyro_bias_sigma * randn3();
    ba = o.initial_accel_bias_sigma * randn3();
  }
  ImuSamples imu;
  imu.reserve(times.size());
  if (gt) {
    gt->clear();
    gt->reserve(times.size());
  }
  for (const Timestamp t : times) {
    const MotionState s = motion.State(t, o.start_time);
    ImuSample m;
    m.t = t;
    const Vec3 a = o.imu_gravity ? Vec3(s.a_W - GravityW()) : s.a_W;
    m.gyro = s.omega_B + bg;
    m.accel = s.T_W_B.so3().conjugate() * a + ba;
    if (o.imu_noise) {
      m.gyro += sg * randn3();
      m.accel += sa * randn3();
    }
    imu.push_back(m);
    if (gt) {
      GroundTruthState g;
      g.t = t;
      g.T_W_B = s.T_W_B;
      g.v_W = s.v_W;
      g.gyro_bias = bg;
      g.accel_bias = ba;
      gt->push_back(g);
    }
    if (o.imu_bias) {
      bg += rg * randn3();
      ba += ra * randn3();
    }
  }
  return imu;
}

}  // namespace dkvins::sim
