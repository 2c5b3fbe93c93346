// Micro-benchmarks of the IMU hot paths: imu::Preintegration::Add over 10 samples (one camera
// interval at 200 Hz / 20 Hz) and one backend::ImuFactor::Evaluate with all four Jacobians.
// Inputs are deterministic (fixed-seed pseudo-random motion); no assertions, timings only.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <memory>
#include <random>

#include "backend/imu_factor.h"
#include "backend/parameter_blocks.h"
#include "core/lie.h"
#include "imu/preintegration.h"

namespace {

using namespace dkvins;

// n + 1 samples at 200 Hz of a gently rotating, accelerating body (the first only sets t0).
ImuSamples MakeSamples(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  ImuSamples s(n + 1);
  const Timestamp dt_ns = 5000000;  // 200 Hz
  for (int k = 0; k <= n; ++k) {
    const double t = k * 0.005;
    s[k].t = 1000000000 + k * dt_ns;
    s[k].gyro = Vec3(0.3 * std::sin(t), 0.2 * std::cos(t), 0.1) + Vec3(noise(rng), noise(rng), noise(rng));
    s[k].accel = Vec3(0.5 * std::cos(t), 0.2, 9.81) + Vec3(noise(rng), noise(rng), noise(rng));
  }
  return s;
}

void BM_PreintegrationAdd10(benchmark::State& state) {
  const ImuSamples samples = MakeSamples(10, 1);
  const ImuNoise noise;
  const Vec3 bg(0.001, -0.002, 0.0005), ba(0.02, -0.01, 0.03);
  for (auto _ : state) {
    imu::Preintegration pre(bg, ba, noise);
    for (const auto& s : samples) pre.Add(s);
    benchmark::DoNotOptimize(pre.delta_p().data());
    benchmark::DoNotOptimize(pre.sqrt_information().data());
  }
  state.SetItemsProcessed(state.iterations() * 10);
}
BENCHMARK(BM_PreintegrationAdd10);

void BM_ImuFactorEvaluateWithJacobians(benchmark::State& state) {
  // A keyframe interval of 0.1 s (20 samples), states i and j near the prediction.
  auto pre = std::make_shared<imu::Preintegration>(Vec3::Zero(), Vec3::Zero(), ImuNoise());
  pre->Add(MakeSamples(20, 2));
  imu::NavState si;
  si.T_W_B = SE3(Quat(Eigen::AngleAxisd(0.3, Vec3(0.2, 0.5, 1.0).normalized())), Vec3(1.0, 2.0, 0.5));
  si.v_W = Vec3(0.5, -0.2, 0.1);
  imu::NavState sj = pre->Predict(si);
  sj.T_W_B = sj.T_W_B.Plus((Vec6() << 0.01, -0.02, 0.005, 0.002, -0.001, 0.003).finished());

  std::array<double, 7> pi{}, pj{};
  PoseToBlock(si.T_W_B, pi.data());
  PoseToBlock(sj.T_W_B, pj.data());
  std::array<double, 9> sbi{}, sbj{};
  for (int k = 0; k < 3; ++k) {
    sbi[k] = si.v_W[k];
    sbj[k] = sj.v_W[k];
    sbi[3 + k] = 0.001 * (k + 1);  // biases slightly off the linearization point
    sbj[6 + k] = -0.01 * (k + 1);
  }
  const double* params[4] = {pi.data(), sbi.data(), pj.data(), sbj.data()};
  std::array<double, 15> residuals{};
  std::array<double, 15 * 7> j0{}, j2{};
  std::array<double, 15 * 9> j1{}, j3{};
  double* jacobians[4] = {j0.data(), j1.data(), j2.data(), j3.data()};
  const backend::ImuFactor factor(pre);
  for (auto _ : state) {
    const bool ok = factor.Evaluate(params, residuals.data(), jacobians);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(residuals.data());
    benchmark::DoNotOptimize(j3.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ImuFactorEvaluateWithJacobians);

}  // namespace

BENCHMARK_MAIN();
