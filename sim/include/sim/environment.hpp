// Environment models: circular orbit, gravity gradient [001 2.42], solar radiation pressure [001 2.43],
// residual dipole in a dipole field [001 2.44-2.45], aerodynamic drag with an exponential atmosphere
// [001 2.46], and scripted body-frame torque profiles. Every function is pure; Environment bundles them.
#pragma once

#include "sim/math.hpp"

#include <vector>

namespace adcs::sim {

constexpr double kMuEarth = 3.986004418e14;      //!< [m^3/s^2]
constexpr double kEarthRadius = 6378137.0;       //!< [m] equatorial
constexpr double kEarthRate = 7.2921150e-5;      //!< [rad/s] sidereal rotation
constexpr double kSolarConstant = 1367.0;        //!< [W/m^2] [001 2.43]
constexpr double kSpeedOfLight = 299792458.0;    //!< [m/s]
constexpr double kEarthDipole = 7.96e15;         //!< [T m^3] M of [001 2.45]

struct OrbitParams {
  double altitude_m = 700e3;          //!< [m] above kEarthRadius
  double inclination_rad = 98.0 * kDeg;  //!< [rad]
  double raan_rad = 0.0;              //!< [rad] right ascension of the ascending node (held fixed)
  double arg_lat0_rad = 0.0;          //!< [rad] argument of latitude at t = 0
  double mu = kMuEarth;               //!< [m^3/s^2]
};

struct OrbitState {
  Vec3 r_N = Vec3::Zero();  //!< [m] position, inertial frame
  Vec3 v_N = Vec3::Zero();  //!< [m/s] velocity, inertial frame
};

/// Two-body circular orbit, propagated in closed form (argument of latitude u = u0 + n t).
class CircularOrbit {
 public:
  explicit CircularOrbit(const OrbitParams& p = OrbitParams{});
  OrbitState at(double t) const;
  double radius() const { return radius_; }          //!< [m]
  double mean_motion() const { return n_; }          //!< [rad/s]
  double period() const { return 2.0 * kPi / n_; }   //!< [s]
  double speed() const { return radius_ * n_; }      //!< [m/s]

 private:
  OrbitParams p_;
  double radius_;
  double n_;
  Vec3 p_hat_;  //!< ascending-node direction
  Vec3 q_hat_;  //!< in-plane, 90 deg ahead of p_hat_
};

/// Gravity-gradient torque 3 mu / R^3 * r_hat_B x (J r_hat_B). r_B: position in body components.
Vec3 gravity_gradient_torque(const Mat3& J, const Vec3& r_B, double mu);

struct SrpParams {
  bool enabled = false;
  double area_m2 = 0.06;             //!< [m^2] illuminated area A_s
  double reflectance = 0.6;          //!< [-] r of [001 2.43], 0..1
  Vec3 normal_B = Vec3::UnitX();     //!< [-] outward normal of the illuminated surface (unit)
  Vec3 cp_minus_cg_B = Vec3::Zero(); //!< [m] c_ps - c_g
  double solar_constant = kSolarConstant;  //!< [W/m^2]
};

/// SRP torque on a single flat surface: F = -(Fs/c) A (1+r) cos(alpha) s_B, tau = (c_ps - c_g) x F,
/// cos(alpha) = max(0, n . s). s_B: unit vector spacecraft->Sun in body components. Zero if !sunlit.
Vec3 srp_torque(const SrpParams& p, const Vec3& s_B, bool is_sunlit);

/// Cylindrical Earth shadow: false when the spacecraft is behind the Earth w.r.t. the Sun direction s_N.
bool sunlit(const Vec3& r_N, const Vec3& s_N);

struct MagneticParams {
  bool enabled = false;
  Vec3 dipole_B = Vec3::Zero();   //!< [A m^2] residual dipole D
  double earth_moment = kEarthDipole;  //!< [T m^3] M
  double tilt_rad = 0.0;          //!< [rad] dipole tilt from -z_N (rotates with the Earth)
};

/// Dipole field B(r) = M / |r|^3 (3 (m.r_hat) r_hat - m), m: unit dipole axis (N). |B| = 2M/R^3 at the pole.
Vec3 dipole_field(const Vec3& r_N, const Vec3& m_hat_N, double earth_moment);

/// Unit dipole axis at time t: -z_N tilted by tilt_rad towards x_N at t = 0, rotating at kEarthRate.
Vec3 dipole_axis(double tilt_rad, double t);

struct DragParams {
  bool enabled = false;
  double cd = 2.2;                    //!< [-] drag coefficient
  double area_m2 = 0.06;              //!< [m^2] projected area A
  Vec3 cp_minus_cg_B = Vec3::Zero();  //!< [m] c_pa - c_g
  double rho0_kg_m3 = 3.614e-14;      //!< [kg/m^3] density at h0
  double h0_m = 700e3;                //!< [m] reference altitude
  double scale_height_m = 88667.0;    //!< [m]
};

double exponential_density(const DragParams& p, double altitude_m);

/// Drag torque tau = (c_pa - c_g) x F, F = -0.5 rho Cd A |v|^2 v_hat (v_B: velocity w.r.t. the air, body).
Vec3 drag_torque(const DragParams& p, double rho, const Vec3& v_B);

enum class ProfileKind { constant, sinusoid, orbital_sinusoid };

/// Scripted disturbance in the body frame: constant value, or amplitude * sin(2 pi t / period + phase),
/// active on [start_s, end_s).
struct Profile {
  ProfileKind kind = ProfileKind::constant;
  Vec3 amplitude_Nm = Vec3::Zero();  //!< [N m] value (constant) or amplitude (sinusoids)
  double period_s = 1.0;             //!< [s] (orbital_sinusoid: orbit period when <= 0)
  double phase_rad = 0.0;            //!< [rad]
  double start_s = 0.0;              //!< [s]
  double end_s = 1e300;              //!< [s]
};

Vec3 profile_torque(const Profile& p, double t);

struct EnvironmentParams {
  OrbitParams orbit;
  Vec3 sun_N = Vec3::UnitX();  //!< [-] unit vector to the Sun, inertial (held fixed over a run)
  bool gravity_gradient = false;
  SrpParams srp;
  MagneticParams magnetic;
  DragParams drag;
  std::vector<Profile> profiles;
};

/// External torque by source, body frame [N m].
struct TorqueBreakdown {
  Vec3 gravity_gradient = Vec3::Zero();
  Vec3 srp = Vec3::Zero();
  Vec3 magnetic = Vec3::Zero();
  Vec3 drag = Vec3::Zero();
  Vec3 profiles = Vec3::Zero();
  Vec3 total() const { return gravity_gradient + srp + magnetic + drag + profiles; }
};

/// Everything of the environment that depends on time only (not on attitude), evaluated once per instant.
struct EnvironmentAtTime {
  double t = 0.0;
  OrbitState orbit;
  Vec3 r_hat_N = Vec3::UnitX();    //!< [-] orbit position direction
  double gg_gain = 0.0;            //!< [1/s^2] 3 mu / R^3
  bool sunlit = true;
  Vec3 B_N = Vec3::Zero();         //!< [T] geomagnetic field, inertial
  Vec3 profiles_B = Vec3::Zero();  //!< [N m] scripted torques, body frame
};

class Environment {
 public:
  explicit Environment(const EnvironmentParams& p = EnvironmentParams{});
  const EnvironmentParams& params() const { return p_; }
  const CircularOrbit& orbit() const { return orbit_; }
  bool any_attitude_dependent() const;

  /// External torque at time t for attitude A_BN (J: true inertia) and orbit state o.
  TorqueBreakdown torque(double t, const Mat3& A_BN, const Mat3& J, const OrbitState& o) const;
  Vec3 torque_total(double t, const Mat3& A_BN, const Mat3& J, const OrbitState& o) const;

  /// Time-only part at t; torque(at, ...) then adds the attitude-dependent part (same result as above).
  EnvironmentAtTime at(double t) const;
  TorqueBreakdown torque(const EnvironmentAtTime& e, const Mat3& A_BN, const Mat3& J) const;

 private:
  EnvironmentParams p_;
  CircularOrbit orbit_;
  double rho_;  //!< [kg/m^3] density at the (constant) orbit altitude
  double srp_gain_ = 0.0;   //!< [N] -(Fs/c) A (1+r)
  double drag_gain_ = 0.0;  //!< [kg/s] -0.5 rho Cd A |v| (|v| constant on a circular orbit)
  std::vector<Profile> profiles_;  //!< with orbital periods resolved
};


// ---- inline definitions (hot path of the RK4 stages) ----

inline Vec3 srp_torque(const SrpParams& p, const Vec3& s_B, bool is_sunlit) {
  if (!is_sunlit) {
    return Vec3::Zero();
  }
  const double cos_alpha = p.normal_B.dot(s_B);
  if (cos_alpha <= 0.0) {
    return Vec3::Zero();
  }
  const Vec3 F = -(p.solar_constant / kSpeedOfLight) * p.area_m2 * (1.0 + p.reflectance) * cos_alpha * s_B;
  return p.cp_minus_cg_B.cross(F);
}

inline Vec3 drag_torque(const DragParams& p, double rho, const Vec3& v_B) {
  const Vec3 F = -0.5 * rho * p.cd * p.area_m2 * v_B.norm() * v_B;
  return p.cp_minus_cg_B.cross(F);
}

inline TorqueBreakdown Environment::torque(const EnvironmentAtTime& e, const Mat3& A_BN, const Mat3& J) const {
  TorqueBreakdown tb;
  // One product maps every inertial direction used below to the body frame.
  Eigen::Matrix<double, 3, 4> in_N;
  in_N.col(0) = e.r_hat_N;
  in_N.col(1) = p_.sun_N;
  in_N.col(2) = e.B_N;
  in_N.col(3) = e.orbit.v_N;
  const Eigen::Matrix<double, 3, 4> in_B = A_BN * in_N;
  if (p_.gravity_gradient) {
    const Vec3 rh = in_B.col(0);
    tb.gravity_gradient = e.gg_gain * rh.cross(J * rh);
  }
  if (p_.srp.enabled && e.sunlit) {
    const Vec3 s_B = in_B.col(1);
    const double cos_alpha = p_.srp.normal_B.dot(s_B);
    if (cos_alpha > 0.0) {
      tb.srp = p_.srp.cp_minus_cg_B.cross((srp_gain_ * cos_alpha) * s_B);
    }
  }
  if (p_.magnetic.enabled) {
    tb.magnetic = p_.magnetic.dipole_B.cross(in_B.col(2));
  }
  if (p_.drag.enabled) {
    tb.drag = p_.drag.cp_minus_cg_B.cross(drag_gain_ * in_B.col(3));
  }
  tb.profiles = e.profiles_B;
  return tb;
}

}  // namespace adcs::sim
