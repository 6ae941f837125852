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
    friction_ = friction_ || (w.coulomb_Nm != 0.0) || (w.viscous_Nms != 0.0);
  }
  x_.head<4>() = quat_identity();
  env_active_ = env_.any_attitude_dependent() || !p_.environment.profiles.empty();
  env_trk_ = env_.tracker();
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
  State dx;
  derivative_into(x, e, dx);
  return dx;
}

void Plant::derivative_into(const State& x, const EnvironmentAtTime& e, State& dx) const {
  derivative_n<-1>(x, e, dx);
}

template <int kWheels>
void Plant::derivative_n(const State& x, const EnvironmentAtTime& e, State& dx) const {
  const int n_wheels = (kWheels >= 0) ? kWheels : p_.n_wheels;
  // Written with scalars: the 3-vectors of this hot path cost more in SSE2 shuffles than in arithmetic.
  const double q1 = x(0);
  const double q2 = x(1);
  const double q3 = x(2);
  const double q4 = x(3);
  const double wx = x(4);
  const double wy = x(5);
  const double wz = x(6);
  const Mat3& Jm = J_mode_;
  // H = J_mode w + sum_free a_i h_i;  r = u + tau_ext, u = -sum_free a_i hdot_i.
  double Hx = Jm(0, 0) * wx + Jm(0, 1) * wy + Jm(0, 2) * wz;
  double Hy = Jm(1, 0) * wx + Jm(1, 1) * wy + Jm(1, 2) * wz;
  double Hz = Jm(2, 0) * wx + Jm(2, 1) * wy + Jm(2, 2) * wz;
  double rx = 0.0;
  double ry = 0.0;
  double rz = 0.0;
  if (env_active_) {
    const Vec3 tau = env_.torque_total(e, attitude_matrix(x.head<4>()), p_.inertia);
    rx = tau(0);
    ry = tau(1);
    rz = tau(2);
  }
  for (int i = 7; i < kStateSize; ++i) {
    dx(i) = 0.0;
  }
  for (int i = 0; i < n_wheels; ++i) {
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
    const Vec3& a = wp.axis_B;
    const double h = x(7 + i);
    double drive = (c.failure == WheelFailure::none) ? (x(11 + i) + c.bias_Nm) : 0.0;
    if ((h >= wp.momentum_max && drive > 0.0) || (h <= -wp.momentum_max && drive < 0.0)) {
      drive = 0.0;
    }
    double hdot = drive;
    if (friction_) {  // with zero coefficients the friction term is exactly 0: skipped
      const double rel = h / wp.spin_inertia - (a(0) * wx + a(1) * wy + a(2) * wz);
      hdot = drive - (wp.coulomb_Nm * sgn(rel) + wp.viscous_Nms * rel);
    }
    dx(7 + i) = hdot;
    Hx += a(0) * h;
    Hy += a(1) * h;
    Hz += a(2) * h;
    rx -= a(0) * hdot;
    ry -= a(1) * hdot;
    rz -= a(2) * hdot;
  }
  // J_mode wdot = u + tau_ext - w x H
  rx -= wy * Hz - wz * Hy;
  ry -= wz * Hx - wx * Hz;
  rz -= wx * Hy - wy * Hx;
  const Mat3& Ji = J_mode_inv_;
  const double ax = Ji(0, 0) * rx + Ji(0, 1) * ry + Ji(0, 2) * rz;
  const double ay = Ji(1, 0) * rx + Ji(1, 1) * ry + Ji(1, 2) * rz;
  const double az = Ji(2, 0) * rx + Ji(2, 1) * ry + Ji(2, 2) * rz;
  dx(4) = ax;
  dx(5) = ay;
  dx(6) = az;
  // 0.5 Omega(w) q of [001 2.17-2.18], written out: [q4 w + e x w; -w . e] / 2.
  dx(0) = 0.5 * (q4 * wx + (q2 * wz - q3 * wy));
  dx(1) = 0.5 * (q4 * wy + (q3 * wx - q1 * wz));
  dx(2) = 0.5 * (q4 * wz + (q1 * wy - q2 * wx));
  dx(3) = -0.5 * (wx * q1 + wy * q2 + wz * q3);
  for (int i = 0; i < n_wheels; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    if (cond_[k].failure == WheelFailure::stuck) {
      const Vec3& a = p_.wheels[k].axis_B;
      dx(7 + i) = p_.wheels[k].spin_inertia * (a(0) * ax + a(1) * ay + a(2) * az);
    }
  }
}

void Plant::step(double t, double dt) {
  // The wheel count as a constant lets the compiler unroll the derivative's wheel loops (same operations).
  switch (p_.n_wheels) {
    case 3: step_n<3>(t, dt); break;
    case 4: step_n<4>(t, dt); break;
    default: step_n<-1>(t, dt); break;
  }
}

template <int kWheels>
void Plant::step_n(double t, double dt) {
  EnvironmentAtTime e0;
  EnvironmentAtTime eh;
  EnvironmentAtTime e1;
  if (env_active_) {
    // The previous step's end time t' = t_prev + dt can differ from t by the rounding of the caller's time
    // arithmetic (a few ulp): the environment at t' is then used for t (a time offset < 1e-12 s).
    const bool same_t = env_cache_valid_ && std::fabs(env_cache_.t - t) <= 1e-15 * std::max(1.0, std::fabs(t));
    e0 = same_t ? env_cache_ : env_.at(t, env_trk_);
    eh = env_.at(t + 0.5 * dt, env_trk_);
    e1 = env_.at(t + dt, env_trk_);
    env_cache_ = e1;
    env_cache_valid_ = true;
  }
  State k1;
  State k2;
  State k3;
  State k4;
  derivative_n<kWheels>(x_, e0, k1);
  derivative_n<kWheels>(x_ + (0.5 * dt) * k1, eh, k2);
  derivative_n<kWheels>(x_ + (0.5 * dt) * k2, eh, k3);
  derivative_n<kWheels>(x_ + dt * k3, e1, k4);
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
