// Rigid body + N <= 4 reaction wheels (gyrostat), integrated with fixed-step RK4.
//
// State x = [q_BN (4), w_BN_B (3), h (4), m (4)]:
//   h_i  [N m s] axial angular momentum of wheel i in the inertial sense, h_i = Js_i (Omega_i + a_i . w),
//        Omega_i the rotor speed relative to the body;
//   m_i  [N m]   lagged motor torque (first-order lag of the clipped command; equal to it if the lag is 0).
// Equations (docs/sim.md, Dynamics, [001 2.25-2.28] with the ordinary cross product, not the S of [001 2.29]):
//   J_w wdot = -w x (J_w w + sum a_i h_i) + u + tau_ext,   u = -sum a_i hdot_i,
//   hdot_i = drive_i + friction_i,   qdot = 0.5 Omega(w) q [001 2.17-2.18],
// where J_w = J_total - sum Js_i a_i a_i^T (J_total: inertia with the rotors locked, as given in scenarios).
// A stuck (seized) wheel rotates with the body: its Js a a^T goes back into the body inertia, its h is
// Js a.w, and at the seizure instant the relative rotor momentum is transferred to the body conserving
// the total angular momentum.
#pragma once

#include "sim/environment.hpp"
#include "sim/math.hpp"

#include <array>

namespace adcs::sim {

constexpr int kStateSize = 7 + 2 * kMaxWheels;
using State = Eigen::Matrix<double, kStateSize, 1>;

enum class WheelFailure { none, no_torque, stuck };

struct WheelParams {
  Vec3 axis_B = Vec3::UnitX();     //!< [-] spin axis, body frame (unit)
  double spin_inertia = 4.77e-5;   //!< [kg m^2] Js
  double torque_max = 2e-3;        //!< [N m] command clip
  double momentum_max = 30e-3;     //!< [N m s] |h| limit: drive torque cut when pushing past it
  double coulomb_Nm = 0.0;         //!< [N m] Coulomb friction magnitude
  double viscous_Nms = 0.0;        //!< [N m s] viscous friction coefficient (times relative speed)
  double motor_tau_s = 0.0;        //!< [s] first-order motor lag time constant (0: none)
  double h0_Nms = 0.0;             //!< [N m s] initial h
};

/// Per-wheel operating condition, piecewise constant in time (changed by faults).
struct WheelCondition {
  WheelFailure failure = WheelFailure::none;
  double bias_Nm = 0.0;  //!< [N m] added to the drive torque while the motor works (not clipped)
};

struct PlantParams {
  Mat3 inertia = Mat3::Identity();  //!< [kg m^2] true total inertia, rotors locked
  int n_wheels = 0;
  std::array<WheelParams, kMaxWheels> wheels{};
  EnvironmentParams environment;
};

/// Rotational energy and momentum diagnostics.
struct PlantDiagnostics {
  Vec3 H_B = Vec3::Zero();  //!< [N m s] total angular momentum, body components
  Vec3 H_N = Vec3::Zero();  //!< [N m s] A^T H_B
  double energy = 0.0;      //!< [J] 0.5 w^T J_w w + sum h_i^2 / (2 Js_i)
};

class Plant {
 public:
  explicit Plant(const PlantParams& p);

  const PlantParams& params() const { return p_; }
  const Environment& environment() const { return env_; }
  int n_wheels() const { return p_.n_wheels; }

  const State& state() const { return x_; }
  Quat q_BN() const { return x_.head<4>(); }
  Vec3 w_BN_B() const { return x_.segment<3>(4); }
  double h(int i) const { return x_(7 + i); }
  double motor_torque(int i) const { return x_(11 + i); }
  /// Rotor speed relative to the body [rad/s].
  double wheel_speed(int i) const;

  void set_attitude(const Quat& q_BN);
  void set_rate(const Vec3& w_BN_B);
  void set_wheel_momentum(int i, double h);

  /// Wheel torque commands [N m] (motor torque on the rotor, body gets the opposite), held until changed.
  /// Clipped to +-torque_max. With no motor lag the motor torque follows immediately.
  void set_command(const std::array<double, kMaxWheels>& torque_Nm);
  const std::array<double, kMaxWheels>& command() const { return cmd_; }

  /// Change the condition of wheel i (fault injection). A transition to stuck seizes the rotor.
  void set_condition(int i, const WheelCondition& c);
  const WheelCondition& condition(int i) const { return cond_[static_cast<std::size_t>(i)]; }

  /// One RK4 step of dt from time t (external torques evaluated at every stage); renormalizes q.
  /// The time-only environment of the stages comes from Environment::at(t, tracker) (equal to at(t) up to
  /// rounding, see AngleTracker).
  void step(double t, double dt);

  /// State derivative (exposed for tests).
  State derivative(double t, const State& x) const;
  State derivative(const State& x, const EnvironmentAtTime& e) const;

  /// Actual rate of change of each wheel momentum at the current state [N m] (hdot_i).
  std::array<double, kMaxWheels> hdot(double t) const;

  PlantDiagnostics diagnostics() const;
  TorqueBreakdown external_torque(double t) const;

 private:
  void update_mode_inertia();
  /// dx = f(x) for the time-only environment e (no allocation; the hot path of step()).
  void derivative_into(const State& x, const EnvironmentAtTime& e, State& dx) const;
  /// derivative_into with the wheel count fixed at compile time (kWheels >= 0) or read from the params (-1).
  template <int kWheels>
  void derivative_n(const State& x, const EnvironmentAtTime& e, State& dx) const;
  template <int kWheels>
  void step_n(double t, double dt);

  PlantParams p_;
  Environment env_;
  State x_ = State::Zero();
  std::array<double, kMaxWheels> cmd_{};
  std::array<WheelCondition, kMaxWheels> cond_{};
  Mat3 J_w_;        //!< J_total - sum Js a a^T
  Mat3 J_mode_;     //!< J_w + sum over stuck wheels Js a a^T
  Mat3 J_mode_inv_;
  bool env_active_ = false;
  bool friction_ = false;  //!< any wheel with Coulomb or viscous friction
  EnvironmentAtTime env_cache_;  //!< time-only environment at the end of the last step
  bool env_cache_valid_ = false;
  EnvironmentTracker env_trk_;   //!< incremental sin/cos of the environment angles for step()
};

}  // namespace adcs::sim
