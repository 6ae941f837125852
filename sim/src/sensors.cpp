#include "sim/sensors.hpp"

#include <cmath>

namespace adcs::sim {

StarTracker::StarTracker(const StarTrackerParams& p, std::uint64_t seed)
    : p_(p), q_SB_true_(quat_mul(p.q_SB, quat_from_rotvec(p.misalignment_rad))), rng_(seed) {}

Vec3 StarTracker::attitude_sigma() const {
  return p_.noise_enabled ? Vec3(p_.attitude_noise_rad / p_.datasheet_sigma) : Vec3(Vec3::Zero());
}

Vec3 StarTracker::rate_sigma() const {
  return p_.noise_enabled ? Vec3(p_.rate_noise_rad_s / p_.datasheet_sigma) : Vec3(Vec3::Zero());
}

bool StarTracker::blinded(double t, const Quat& q_BN, const Vec3& sun_N) const {
  for (const TimeWindow& w : p_.outages) {
    if (w.contains(t)) {
      return true;
    }
  }
  if (p_.sun_exclusion_half_angle_rad > 0.0) {
    const Quat q_SN = quat_mul(q_BN, q_SB_true_);
    const Vec3 boresight_N = attitude_matrix(q_SN).row(2).transpose();
    const double c = boresight_N.dot(sun_N) / sun_N.norm();
    if (c > std::cos(p_.sun_exclusion_half_angle_rad)) {
      return true;
    }
  }
  if (p_.box.enabled) {
    const Vec3 phi_deg = quat_to_rotvec(q_BN) / kDeg;
    bool inside = true;
    bool any_axis = false;
    for (int i = 0; i < 3; ++i) {
      if (!p_.box.axes[static_cast<std::size_t>(i)]) {
        continue;
      }
      any_axis = true;
      const double v = p_.box.use_abs ? std::fabs(phi_deg(i)) : phi_deg(i);
      inside = inside && (v >= p_.box.lo_deg) && (v <= p_.box.hi_deg);
    }
    if (any_axis && inside) {
      return true;
    }
  }
  return false;
}

StarTrackerSample StarTracker::measure(double t_exposure, std::int64_t step, const Quat& q_BN, const Vec3& w_BN_B,
                                       const Vec3& sun_N) {
  const Vec3 sa = attitude_sigma();
  const Vec3 sr = rate_sigma();
  Vec3 dth;
  Vec3 dw;
  for (int i = 0; i < 3; ++i) {
    dth(i) = sa(i) * rng_.normal();
  }
  for (int i = 0; i < 3; ++i) {
    dw(i) = sr(i) * rng_.normal();
  }
  StarTrackerSample s;
  s.sample_time_s = t_exposure;
  s.sample_step = step;
  if (blinded(t_exposure, q_BN, sun_N)) {
    s.status = StarTrackerStatus::sun_blind;
    s.q_BN = quat_identity();
    s.w_BN_B = Vec3::Zero();
    return s;
  }
  const Quat q_SN_meas = quat_mul(quat_mul(q_BN, q_SB_true_), quat_from_rotvec(dth));
  s.q_BN = quat_mul(q_SN_meas, quat_conj(p_.q_SB)).normalized();
  const Vec3 w_S = attitude_matrix(q_SB_true_) * w_BN_B + dw;
  s.w_BN_B = attitude_matrix(p_.q_SB).transpose() * w_S;
  s.status = StarTrackerStatus::valid;
  return s;
}

Tachometer::Tachometer(const TachometerParams& p, std::uint64_t seed) : p_(p), rng_(seed) {}

double Tachometer::measure(double true_speed_rad_s) {
  const double n = rng_.normal();
  double v = true_speed_rad_s + p_.noise_rad_s * n;
  if (p_.quantum_rad_s > 0.0) {
    v = p_.quantum_rad_s * std::round(v / p_.quantum_rad_s);
  }
  return v;
}

Gyro::Gyro(const GyroParams& p, std::uint64_t seed) : p_(p), rng_(seed) {}

Vec3 Gyro::measure(const Vec3& w_BN_B, double period_s) {
  Vec3 n_w, n_rw, n_gm;
  for (int i = 0; i < 3; ++i) n_w(i) = rng_.normal();
  for (int i = 0; i < 3; ++i) n_rw(i) = rng_.normal();
  for (int i = 0; i < 3; ++i) n_gm(i) = rng_.normal();
  const double k = p_.noise_enabled ? 1.0 : 0.0;
  const double T = period_s;
  b_rw_ += k * p_.rrw_rad_s_rt_s * std::sqrt(T) * n_rw;
  if (p_.bias_instability_tau_s > 0.0) {
    const double a = std::exp(-T / p_.bias_instability_tau_s);
    b_gm_ = a * b_gm_ + k * p_.bias_instability_rad_s * std::sqrt(1.0 - a * a) * n_gm;
  }
  const Vec3 scaled = w_BN_B + p_.scale_factor.cwiseProduct(w_BN_B);
  return scaled + bias() + k * (p_.arw_rad_rt_s / std::sqrt(T)) * n_w;
}

}  // namespace adcs::sim
