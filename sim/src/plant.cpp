#include "sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace adcs::sim {
namespace {

double sgn(double v) { return (v > 0.0) ? 1.0 : ((v < 0.0) ? -1.0 : 0.0); }

double clip(double v, double lim) { return std::min(lim, std::max(-lim, v)); }

}  // namespace

Plant::Plant(const PlantParams& p) : p_(p), env_(p.environment) {
  if (p_.n_wheels < 0 || p_.n_wheels > kMaxWheels) {
    throw std::invalid_argument("Plant: n_wheels must be 0..4");
  }
  J_w_ = p_.inertia;
  for (int i = 0; i < p_.n_wheels; ++i) {
    WheelParams& w = p_.wheels[static_cast<std::size_t>(i)];
    w.axis_B.normalize();
    J_w_ -= w.spin_inertia * w.axis_B * w.axis_B.transpose();
    x_(7 + i) = w.h0_Nms;
  }
  x_.head<4>() = quat_identity();
  env_active_ = env_.any_attitude_dependent() || !p_.environment.profiles.empty();
  update_mode_inertia();
}

void Plant::update_mode_inertia() {
  J_mode_ = J_w_;
  for (int i = 0; i < p_.n_wheels; ++i) {
    if (cond_[static_cast<std::size_t>(i)].failure == WheelFailure::stuck) {
      const WheelParams& w = p_.wheels[static_cast<std::size_t>(i)];
      J_mode_ += w.spin_inertia * w.axis_B * w.axis_B.transpose();
    }
  }
  J_mode_inv_ = J_mode_.inverse();
}

double Plant::wheel_speed(int i) const {
  const WheelParams& w = p_.wheels[static_cast<std::size_t>(i)];
  return x_(7 + i) / w.spin_inertia - w.axis_B.dot(w_BN_B());
}

void Plant::set_attitude(const Quat& q_BN) { x_.head<4>() = q_BN.normalized(); }

void Plant::set_rate(const Vec3& w_BN_B) {
  x_.segment<3>(4) = w_BN_B;
  for (int i = 0; i < p_.n_wheels; ++i) {
    if (cond_[static_cast<std::size_t>(i)].failure == WheelFailure::stuck) {
      const WheelParams& w = p_.wheels[static_cast<std::size_t>(i)];
      x_(7 + i) = w.spin_inertia * w.axis_B.dot(w_BN_B);
    }
  }
}

void Plant::set_wheel_momentum(int i, double h) { x_(7 + i) = h; }

void Plant::set_command(const std::array<double, kMaxWheels>& torque_Nm) {
  for (int i = 0; i < kMaxWheels; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    if (i >= p_.n_wheels) {
      cmd_[k] = 0.0;
      continue;
    }
    const double v = std::isfinite(torque_Nm[k]) ? torque_Nm[k] : 0.0;
    cmd_[k] = clip(v, p_.wheels[k].torque_max);
    if (p_.wheels[k].motor_tau_s <= 0.0) {
      x_(11 + i) = cmd_[k];
    }
  }
}

void Plant::set_condition(int i, const WheelCondition& c) {
  const std::size_t k = static_cast<std::size_t>(i);
  const bool seize = (c.failure == WheelFailure::stuck) && (cond_[k].failure != WheelFailure::stuck);
  if (!seize) {
    cond_[k] = c;
    update_mode_inertia();
    return;
  }
  // Seizure: total angular momentum is conserved while the rotor's relative momentum goes to the body.
  const PlantDiagnostics before = diagnostics();
  cond_[k] = c;
  update_mode_inertia();
  Vec3 H_rest = Vec3::Zero();
  for (int j = 0; j < p_.n_wheels; ++j) {
    if (cond_[static_cast<std::size_t>(j)].failure != WheelFailure::stuck) {
      H_rest += p_.wheels[static_cast<std::size_t>(j)].axis_B * x_(7 + j);
    }
  }
  set_rate(J_mode_inv_ * (before.H_B - H_rest));
}

State Plant::derivative(double t, const State& x) const { return derivative(x, env_.at(t)); }

State Plant::derivative(const State& x, const EnvironmentAtTime& e) const {
  State dx = State::Zero();
  const Quat q = x.head<4>();
  const Vec3 w = x.segment<3>(4);
  Vec3 tau_ext = Vec3::Zero();
  if (env_active_) {
    tau_ext = env_.torque(e, attitude_matrix(q), p_.inertia).total();
  }
  Vec3 H = J_mode_ * w;
  Vec3 u = Vec3::Zero();
  for (int i = 0; i < p_.n_wheels; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const WheelParams& wp = p_.wheels[k];
    const WheelCondition& c = cond_[k];
    if (wp.motor_tau_s > 0.0) {
      dx(11 + i) = (cmd_[k] - x(11 + i)) / wp.motor_tau_s;
    }
    if (c.failure == WheelFailure::stuck) {
      dx(11 + i) = 0.0;
      continue;
    }
    const double h = x(7 + i);
    double drive = (c.failure == WheelFailure::none) ? (x(11 + i) + c.bias_Nm) : 0.0;
    if ((h >= wp.momentum_max && drive > 0.0) || (h <= -wp.momentum_max && drive < 0.0)) {
      drive = 0.0;
    }
    const double rel = h / wp.spin_inertia - wp.axis_B.dot(w);
    const double hdot = drive - (wp.coulomb_Nm * sgn(rel) + wp.viscous_Nms * rel);
    dx(7 + i) = hdot;
    H += wp.axis_B * h;
    u -= wp.axis_B * hdot;
  }
  const Vec3 wdot = J_mode_inv_ * (u + tau_ext - w.cross(H));
  dx.segment<3>(4) = wdot;
  // 0.5 Omega(w) q of [001 2.17-2.18], written out: [q4 w + e x w; -w . e] / 2.
  const Vec3 qv = q.head<3>();
  dx.head<3>() = 0.5 * (q(3) * w + qv.cross(w));
  dx(3) = -0.5 * w.dot(qv);
  for (int i = 0; i < p_.n_wheels; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    if (cond_[k].failure == WheelFailure::stuck) {
      dx(7 + i) = p_.wheels[k].spin_inertia * p_.wheels[k].axis_B.dot(wdot);
    }
  }
  return dx;
}

void Plant::step(double t, double dt) {
  EnvironmentAtTime e0;
  EnvironmentAtTime eh;
  EnvironmentAtTime e1;
  if (env_active_) {
    e0 = (env_cache_valid_ && env_cache_.t == t) ? env_cache_ : env_.at(t);
    eh = env_.at(t + 0.5 * dt);
    e1 = env_.at(t + dt);
    env_cache_ = e1;
    env_cache_valid_ = true;
  }
  const State k1 = derivative(x_, e0);
  const State k2 = derivative(x_ + (0.5 * dt) * k1, eh);
  const State k3 = derivative(x_ + (0.5 * dt) * k2, eh);
  const State k4 = derivative(x_ + dt * k3, e1);
  x_ += (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  x_.head<4>().normalize();
  for (int i = 0; i < p_.n_wheels; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    if (cond_[k].failure == WheelFailure::stuck) {
      x_(7 + i) = p_.wheels[k].spin_inertia * p_.wheels[k].axis_B.dot(w_BN_B());
    }
  }
}

std::array<double, kMaxWheels> Plant::hdot(double t) const {
  const State dx = derivative(x_, env_.at(t));
  std::array<double, kMaxWheels> out{};
  for (int i = 0; i < p_.n_wheels; ++i) {
    out[static_cast<std::size_t>(i)] = dx(7 + i);
  }
  return out;
}

PlantDiagnostics Plant::diagnostics() const {
  PlantDiagnostics d;
  const Vec3 w = w_BN_B();
  d.H_B = J_mode_ * w;
  d.energy = 0.5 * w.dot(J_w_ * w);
  for (int i = 0; i < p_.n_wheels; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const WheelParams& wp = p_.wheels[k];
    const double h = x_(7 + i);
    if (cond_[k].failure != WheelFailure::stuck) {
      d.H_B += wp.axis_B * h;
    }
    d.energy += 0.5 * h * h / wp.spin_inertia;
  }
  d.H_N = attitude_matrix(q_BN()).transpose() * d.H_B;
  return d;
}

TorqueBreakdown Plant::external_torque(double t) const {
  if (!env_active_) {
    return TorqueBreakdown{};
  }
  return env_.torque(env_.at(t), attitude_matrix(q_BN()), p_.inertia);
}

}  // namespace adcs::sim
