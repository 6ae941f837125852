// Lockstep simulation driver. A closed-loop driver does, for k = 0 .. fsw_steps()-1:
//   const SensorFrame& s = sim.sensors();   // sensors of step k (idempotent: same sample if re-asked)
//   sim.apply_command(cmd_k);               // wheel command answering step k, held over [t_k, t_k+1)
//   sim.advance();                          // integrate to k+1 (sub-steps of sim_dt_s, faults applied)
// truth() is the state at the start of the current step. Sensor noise comes from scenario-seeded
// generators, one stream per sensor; sensors are always drawn once per step (also when a driver does not
// read them), so a run depends only on the scenario and the commands.
#pragma once

#include "sim/plant.hpp"
#include "sim/scenario.hpp"
#include "sim/sensors.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace adcs::sim {

struct WheelCommand {
  std::array<double, kMaxWheels> torque_Nm{};     //!< [N m] motor torque on each rotor
  std::array<bool, kMaxWheels> enabled{{true, true, true, true}};  //!< false: torque forced to 0
};

struct TachSample {
  int n_wheels = 0;
  std::array<double, kMaxWheels> speed_rad_s{};  //!< measured rotor speed relative to the body
  std::array<double, kMaxWheels> h_Nms{};        //!< axial momentum Js (measured speed + a.w), as TruthState
  std::array<bool, kMaxWheels> valid{};
};

struct SensorFrame {
  std::int64_t step = 0;
  double t = 0.0;
  bool star_tracker_enabled = true;
  bool new_star_sample = false;  //!< a new star-tracker sample was taken at this step
  StarTrackerSample star;        //!< latest sample (re-sent until a new one is taken)
  TachSample tach;
  bool gyro_enabled = false;     //!< a gyro is configured: gyro_w_B is this step's sample
  Vec3 gyro_w_B = Vec3::Zero();  //!< [rad/s] gyro sample of this step
};

struct TruthState {
  std::int64_t step = 0;
  double t = 0.0;
  Quat q_BN = quat_identity();
  Vec3 w_BN_B = Vec3::Zero();
  int n_wheels = 0;
  std::array<double, kMaxWheels> h_Nms{};        //!< axial wheel momentum (inertial sense)
  std::array<double, kMaxWheels> speed_rad_s{};  //!< rotor speed relative to the body
  Vec3 tau_ext_B = Vec3::Zero();
  Vec3 H_N = Vec3::Zero();
  double energy_J = 0.0;
  bool star_blinded = false;
};

class Simulation {
 public:
  explicit Simulation(const Scenario& sc);

  const Scenario& scenario() const { return sc_; }
  const Plant& plant() const { return plant_; }
  std::int64_t step() const { return k_; }
  double time() const;
  std::int64_t total_steps() const { return n_steps_; }
  bool done() const { return k_ >= n_steps_; }

  const SensorFrame& sensors();
  void apply_command(const WheelCommand& cmd);
  void advance();
  TruthState truth() const;

 private:
  void apply_faults(double t);

  Scenario sc_;
  Plant plant_;
  StarTracker star_;
  std::array<Tachometer, kMaxWheels> tach_;
  Gyro gyro_;
  std::int64_t k_ = 0;
  std::int64_t n_steps_ = 0;
  int substeps_ = 1;
  std::int64_t star_decimation_ = 1;
  std::int64_t latency_steps_ = 0;
  bool sensors_ready_ = false;
  SensorFrame frame_;
  StarTrackerSample last_star_;
  //! Truth (q_BN, w_BN_B) at the last latency_steps_ + 1 FSW steps, for the star tracker's latency: a ring
  //! allocated once (history_next_: the slot the next step writes).
  std::vector<std::pair<Quat, Vec3>> history_;
  std::size_t history_next_ = 0;
  std::vector<bool> fault_done_;
  std::vector<bool> bias_done_;
  std::size_t events_pending_ = 0;  //!< wheel bias and fault events not applied yet
};

}  // namespace adcs::sim
