#include "sim/simulation.hpp"

#include <cmath>

namespace adcs::sim {
namespace {

std::uint64_t next_seed(std::uint64_t& s) { return splitmix64(s); }

}  // namespace

Simulation::Simulation(const Scenario& sc)
    : sc_(sc),
      plant_(sc.plant),
      star_(sc.star_tracker, 0),
      tach_{{Tachometer(sc.tachometer, 0), Tachometer(sc.tachometer, 0), Tachometer(sc.tachometer, 0),
             Tachometer(sc.tachometer, 0)}},
      gyro_(sc.gyro, 0) {
  std::uint64_t s = sc.seed;
  star_ = StarTracker(sc.star_tracker, next_seed(s));
  for (Tachometer& t : tach_) {
    t = Tachometer(sc.tachometer, next_seed(s));
  }
  gyro_ = Gyro(sc.gyro, next_seed(s));  // drawn after the existing streams: they do not change
  n_steps_ = sc.fsw_steps();
  substeps_ = sc.substeps();
  star_decimation_ = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::llround(1.0 / (sc.star_tracker.rate_hz * sc.fsw_period_s))));
  latency_steps_ = static_cast<std::int64_t>(std::llround(sc.star_tracker.latency_s / sc.fsw_period_s));
  history_.assign(static_cast<std::size_t>(std::max<std::int64_t>(latency_steps_, 0)) + 1U,
                  std::make_pair(Quat(quat_identity()), Vec3(Vec3::Zero())));
  fault_done_.assign(sc.wheel_faults.size(), false);
  bias_done_.assign(sc.wheel_biases.size(), false);
  events_pending_ = sc.wheel_faults.size() + sc.wheel_biases.size();
  plant_.set_attitude(sc.q0_BN);
  plant_.set_rate(sc.w0_BN_B);
  apply_faults(0.0);
}

double Simulation::time() const { return static_cast<double>(k_) * sc_.fsw_period_s; }

void Simulation::apply_faults(double t) {
  if (events_pending_ == 0) {
    return;  // called at every sub-step: nothing left to look at
  }
  const double eps = 1e-9 * std::max(1.0, std::fabs(t));
  for (std::size_t i = 0; i < sc_.wheel_biases.size(); ++i) {
    const WheelBiasEvent& e = sc_.wheel_biases[i];
    if (!bias_done_[i] && e.time_s <= t + eps) {
      WheelCondition c = plant_.condition(e.wheel);
      c.bias_Nm = e.bias_Nm;
      plant_.set_condition(e.wheel, c);
      bias_done_[i] = true;
      --events_pending_;
    }
  }
  for (std::size_t i = 0; i < sc_.wheel_faults.size(); ++i) {
    const WheelFaultEvent& e = sc_.wheel_faults[i];
    if (!fault_done_[i] && e.time_s <= t + eps) {
      WheelCondition c = plant_.condition(e.wheel);
      c.failure = e.failure;
      plant_.set_condition(e.wheel, c);
      fault_done_[i] = true;
      --events_pending_;
    }
  }
}

const SensorFrame& Simulation::sensors() {
  if (sensors_ready_) {
    return frame_;
  }
  const Vec3& sun_N = sc_.plant.environment.sun_N;
  history_[history_next_] = std::make_pair(plant_.q_BN(), plant_.w_BN_B());
  const std::size_t newest = history_next_;
  history_next_ = (history_next_ + 1U) % history_.size();
  frame_.step = k_;
  frame_.t = time();
  frame_.star_tracker_enabled = sc_.star_tracker.enabled;
  frame_.new_star_sample = false;
  if (sc_.star_tracker.enabled && (k_ % star_decimation_) == 0) {
    // every step k wrote one entry (advance() reads the sensors): k + 1 entries, the ring holds latency + 1
    const std::int64_t lag = std::min<std::int64_t>(latency_steps_, k_);
    const std::size_t n = history_.size();
    const auto& h = history_[(newest + n - static_cast<std::size_t>(lag)) % n];
    const double t_exp = static_cast<double>(k_ - lag) * sc_.fsw_period_s;
    last_star_ = star_.measure(t_exp, k_, h.first, h.second, sun_N);
    frame_.new_star_sample = true;
  }
  frame_.star = last_star_;
  frame_.tach.n_wheels = plant_.n_wheels();
  for (int i = 0; i < kMaxWheels; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    if (i < plant_.n_wheels()) {
      const double speed = plant_.wheel_speed(i);
      const double v = tach_[u].measure(speed);
      frame_.tach.speed_rad_s[u] = v;
      // Absolute axial momentum Js (Omega + a.w) (the truth's h, what the FSW limits), carrying the
      // tachometer's speed error: h + Js (measured - true speed). Exactly the truth h without noise/quantum.
      frame_.tach.h_Nms[u] = plant_.h(i) + plant_.params().wheels[u].spin_inertia * (v - speed);
      frame_.tach.valid[u] = sc_.tachometer.enabled;
    } else {
      frame_.tach.speed_rad_s[u] = 0.0;
      frame_.tach.h_Nms[u] = 0.0;
      frame_.tach.valid[u] = false;
    }
  }
  frame_.gyro_enabled = sc_.gyro.enabled;
  if (sc_.gyro.enabled) {
    frame_.gyro_w_B = gyro_.measure(plant_.w_BN_B(), sc_.fsw_period_s);
  }
  sensors_ready_ = true;
  return frame_;
}

void Simulation::apply_command(const WheelCommand& cmd) {
  std::array<double, kMaxWheels> tq{};
  for (std::size_t i = 0; i < static_cast<std::size_t>(kMaxWheels); ++i) {
    tq[i] = cmd.enabled[i] ? cmd.torque_Nm[i] : 0.0;
  }
  plant_.set_command(tq);
}

void Simulation::advance() {
  if (done()) {
    return;
  }
  (void)sensors();  // fixed random stream whether or not the driver read the sensors
  const double dt = sc_.sim_dt_s;
  for (int s = 0; s < substeps_; ++s) {
    const double t = static_cast<double>(k_ * substeps_ + s) * dt;
    apply_faults(t);
    plant_.step(t, dt);
  }
  ++k_;
  sensors_ready_ = false;
  apply_faults(time());
}

TruthState Simulation::truth() const {
  TruthState ts;
  ts.step = k_;
  ts.t = time();
  ts.q_BN = plant_.q_BN();
  ts.w_BN_B = plant_.w_BN_B();
  ts.n_wheels = plant_.n_wheels();
  for (int i = 0; i < plant_.n_wheels(); ++i) {
    ts.h_Nms[static_cast<std::size_t>(i)] = plant_.h(i);
    ts.speed_rad_s[static_cast<std::size_t>(i)] = plant_.wheel_speed(i);
  }
  ts.tau_ext_B = plant_.external_torque(ts.t).total();
  const PlantDiagnostics d = plant_.diagnostics();
  ts.H_N = d.H_N;
  ts.energy_J = d.energy;
  ts.star_blinded = star_.blinded(ts.t, ts.q_BN, sc_.plant.environment.sun_N);
  return ts;
}

}  // namespace adcs::sim
