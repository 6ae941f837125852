#include "sim/environment.hpp"

#include <cmath>

namespace adcs::sim {

CircularOrbit::CircularOrbit(const OrbitParams& p)
    : p_(p), radius_(kEarthRadius + p.altitude_m), n_(std::sqrt(p.mu / (radius_ * radius_ * radius_))) {
  const double cO = std::cos(p.raan_rad);
  const double sO = std::sin(p.raan_rad);
  const double ci = std::cos(p.inclination_rad);
  const double si = std::sin(p.inclination_rad);
  p_hat_ = Vec3(cO, sO, 0.0);
  q_hat_ = Vec3(-sO * ci, cO * ci, si);
}

OrbitState CircularOrbit::at(double t) const {
  const double u = p_.arg_lat0_rad + n_ * t;
  return at_cos_sin(std::cos(u), std::sin(u));
}

OrbitState CircularOrbit::at_cos_sin(double cu, double su) const {
  OrbitState o;
  o.r_N = radius_ * (cu * p_hat_ + su * q_hat_);
  o.v_N = (radius_ * n_) * (-su * p_hat_ + cu * q_hat_);
  return o;
}

Vec3 gravity_gradient_torque(const Mat3& J, const Vec3& r_B, double mu) {
  const double r = r_B.norm();
  const Vec3 rh = r_B / r;
  return (3.0 * mu / (r * r * r)) * rh.cross(J * rh);
}

bool sunlit(const Vec3& r_N, const Vec3& s_N) {
  const double along = r_N.dot(s_N);
  if (along >= 0.0) {
    return true;
  }
  return (r_N - along * s_N).norm() > kEarthRadius;
}

Vec3 dipole_field(const Vec3& r_N, const Vec3& m_hat_N, double earth_moment) {
  const double r = r_N.norm();
  const Vec3 rh = r_N / r;
  return (earth_moment / (r * r * r)) * (3.0 * m_hat_N.dot(rh) * rh - m_hat_N);
}

Vec3 dipole_axis(double tilt_rad, double t) {
  if (tilt_rad == 0.0) {
    return Vec3(0.0, 0.0, -1.0);
  }
  const double th = kEarthRate * t;
  const double st = std::sin(tilt_rad);
  return Vec3(st * std::cos(th), st * std::sin(th), -std::cos(tilt_rad));
}

double exponential_density(const DragParams& p, double altitude_m) {
  return p.rho0_kg_m3 * std::exp(-(altitude_m - p.h0_m) / p.scale_height_m);
}

Vec3 profile_torque(const Profile& p, double t) {
  if (t < p.start_s || t >= p.end_s) {
    return Vec3::Zero();
  }
  switch (p.kind) {
    case ProfileKind::constant:
      return p.amplitude_Nm;
    case ProfileKind::sinusoid:
    case ProfileKind::orbital_sinusoid:
      return std::sin(2.0 * kPi * t / p.period_s + p.phase_rad) * p.amplitude_Nm;
  }
  return Vec3::Zero();
}

void AngleTracker::resync(double theta0, double rate, double t) {
  const double th = theta0 + rate * t;
  c_ref_ = std::cos(th);
  s_ref_ = std::sin(th);
  t_ref_ = t;
  valid_ = true;
  ++resyncs_;
}

Environment::Environment(const EnvironmentParams& p) : p_(p), orbit_(p.orbit), rho_(0.0), profiles_(p.profiles) {
  tilt_sin_ = std::sin(p_.magnetic.tilt_rad);
  tilt_cos_ = std::cos(p_.magnetic.tilt_rad);
  const double R = orbit_.radius();
  gg_gain_ = 3.0 * p_.orbit.mu / (R * R * R);
  field_gain_ = p_.magnetic.earth_moment / (R * R * R);
  rho_ = exponential_density(p_.drag, p_.orbit.altitude_m);
  srp_gain_ = -(p_.srp.solar_constant / kSpeedOfLight) * p_.srp.area_m2 * (1.0 + p_.srp.reflectance);
  drag_gain_ = -0.5 * rho_ * p_.drag.cd * p_.drag.area_m2 * orbit_.speed();
  for (Profile& pr : profiles_) {
    if (pr.kind == ProfileKind::orbital_sinusoid && pr.period_s <= 0.0) {
      pr.period_s = orbit_.period();
    }
  }
}

bool Environment::any_attitude_dependent() const {
  return p_.gravity_gradient || p_.srp.enabled || p_.magnetic.enabled || p_.drag.enabled;
}

EnvironmentAtTime Environment::at(double t) const {
  EnvironmentAtTime e;
  e.t = t;
  if (any_attitude_dependent()) {
    e.orbit = orbit_.at(t);
    const double r = e.orbit.r_N.norm();
    e.r_hat_N = e.orbit.r_N / r;
    e.gg_gain = 3.0 * p_.orbit.mu / (r * r * r);
  }
  if (p_.srp.enabled) {
    e.sunlit = sunlit(e.orbit.r_N, p_.sun_N);
  }
  if (p_.magnetic.enabled) {
    e.B_N = dipole_field(e.orbit.r_N, dipole_axis(p_.magnetic.tilt_rad, t), p_.magnetic.earth_moment);
  }
  for (const Profile& pr : profiles_) {
    e.profiles_B += profile_torque(pr, t);
  }
  return e;
}

EnvironmentTracker Environment::tracker() const {
  EnvironmentTracker trk;
  trk.profiles.resize(profiles_.size());
  return trk;
}

EnvironmentAtTime Environment::at(double t, EnvironmentTracker& trk) const {
  EnvironmentAtTime e;
  e.t = t;
  if (any_attitude_dependent()) {
    double cu = 1.0;
    double su = 0.0;
    trk.orbit.eval(p_.orbit.arg_lat0_rad, orbit_.mean_motion(), t, cu, su);
    // Circular orbit: |r| = R, so r_hat, 3 mu / r^3 and M / r^3 need no norm (equal to at(t) up to rounding).
    const Vec3& P = orbit_.p_hat();
    const Vec3& Q = orbit_.q_hat();
    e.r_hat_N = Vec3(cu * P(0) + su * Q(0), cu * P(1) + su * Q(1), cu * P(2) + su * Q(2));
    e.orbit.r_N = orbit_.radius() * e.r_hat_N;
    const double v = orbit_.speed();
    e.orbit.v_N = Vec3(v * (cu * Q(0) - su * P(0)), v * (cu * Q(1) - su * P(1)), v * (cu * Q(2) - su * P(2)));
    e.gg_gain = gg_gain_;
  }
  if (p_.srp.enabled) {
    // sunlit(): lit unless behind the Earth (r.s < 0) within the shadow cylinder |r - (r.s) s| <= R_E.
    const Vec3& sN = p_.sun_N;
    const double along = e.orbit.r_N.dot(sN);
    e.sunlit = (along >= 0.0) || ((e.orbit.r_N - along * sN).squaredNorm() > kEarthRadius * kEarthRadius);
  }
  if (p_.magnetic.enabled) {
    Vec3 m_hat(0.0, 0.0, -1.0);
    if (p_.magnetic.tilt_rad != 0.0) {
      double ct = 1.0;
      double st = 0.0;
      trk.earth.eval(0.0, kEarthRate, t, ct, st);
      m_hat = Vec3(tilt_sin_ * ct, tilt_sin_ * st, -tilt_cos_);
    }
    // dipole_field() with |r| = R: M / R^3 (3 (m.r_hat) r_hat - m).
    const double mr3 = 3.0 * m_hat.dot(e.r_hat_N);
    e.B_N = field_gain_ * Vec3(mr3 * e.r_hat_N(0) - m_hat(0), mr3 * e.r_hat_N(1) - m_hat(1),
                               mr3 * e.r_hat_N(2) - m_hat(2));
  }
  if (trk.profiles.size() < profiles_.size()) {
    trk.profiles.resize(profiles_.size());  // only if the tracker was not made by tracker()
  }
  for (std::size_t i = 0; i < profiles_.size(); ++i) {
    const Profile& pr = profiles_[i];
    if (t < pr.start_s || t >= pr.end_s) {
      continue;
    }
    if (pr.kind == ProfileKind::constant) {
      e.profiles_B += pr.amplitude_Nm;
      continue;
    }
    double c = 1.0;
    double s = 0.0;
    trk.profiles[i].eval(pr.phase_rad, 2.0 * kPi / pr.period_s, t, c, s);
    e.profiles_B += s * pr.amplitude_Nm;
  }
  return e;
}

TorqueBreakdown Environment::torque(double t, const Mat3& A_BN, const Mat3& J, const OrbitState& o) const {
  EnvironmentAtTime e = at(t);
  if (any_attitude_dependent()) {
    e.orbit = o;
    const double r = o.r_N.norm();
    e.r_hat_N = o.r_N / r;
    e.gg_gain = 3.0 * p_.orbit.mu / (r * r * r);
    e.sunlit = sunlit(o.r_N, p_.sun_N);
    if (p_.magnetic.enabled) {
      e.B_N = dipole_field(o.r_N, dipole_axis(p_.magnetic.tilt_rad, t), p_.magnetic.earth_moment);
    }
  }
  return torque(e, A_BN, J);
}

Vec3 Environment::torque_total(double t, const Mat3& A_BN, const Mat3& J, const OrbitState& o) const {
  return torque(t, A_BN, J, o).total();
}

}  // namespace adcs::sim
