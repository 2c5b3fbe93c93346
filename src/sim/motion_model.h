// Smooth analytic body trajectories for the simulator, with exact derivatives.
//
// Position and Z-Y-X Euler angles (yaw, pitch, roll of a forward-left-up "flight" frame F)
// are sums of sinusoids of a warped time tau(t). tau is 0 during the static start, then a
// C3 ramp (integral of a quintic smoothstep) blends into tau' = 1, so the state is C3 and
// the synthesized IMU is exact. The body (EuRoC IMU) frame has x up, z forward (the cameras
// look along body z): R_W_B = Rz(yaw) Ry(pitch) Rx(roll) R_F_B.
#pragma once
#include <cstdint>
#include <vector>

#include "core/lie.h"
#include "sim/sim_options.h"

namespace dkvins::sim {

struct MotionState {
  double t = 0.0;                   // seconds since the start
  SE3 T_W_B;                        // body -> world
  Vec3 v_W = Vec3::Zero();          // velocity in the world
  Vec3 a_W = Vec3::Zero();          // acceleration in the world (without gravity)
  Vec3 omega_B = Vec3::Zero();      // angular velocity in the body frame
};

// c0 + c1 s + sum_i a_i sin(w_i s + phi_i) and its first two derivatives in s.
struct Signal {
  struct Term {
    double amplitude, frequency, phase;
  };
  double c0 = 0.0, c1 = 0.0;
  std::vector<Term> terms;
  void Eval(double s, double* f, double* df, double* ddf) const;
};

class MotionModel {
 public:
  MotionModel(TrajectoryKind kind, double duration_s, std::uint32_t seed, double static_s = 1.0,
              double blend_s = 1.5);
  explicit MotionModel(const SimOptions& o)
      : MotionModel(o.trajectory, o.duration_s, o.seed, o.static_s, o.blend_s) {}

  MotionState State(double t) const;  // t in seconds since the start, any value >= 0
  MotionState State(Timestamp t, Timestamp start_time) const { return State(ToSeconds(t - start_time)); }

  double duration() const { return duration_; }
  // Mean speed over [0, duration], by sampling at 100 Hz.
  double MeanSpeed() const;
  // Largest |omega| over [0, duration], by sampling at 100 Hz.
  double MaxAngularRate() const;
  // The body axes in the flight frame (x forward, y left, z up).
  static Mat3 R_F_B();

 private:
  // Warped time and its derivatives.
  void Warp(double t, double* tau, double* dtau, double* ddtau) const;

  double duration_, static_, blend_;
  double pos_scale_ = 1.0;  // s = pos_scale * tau for the position signals
  Signal pos_[3];
  Signal yaw_, pitch_, roll_;
};

}  // namespace dkvins::sim
