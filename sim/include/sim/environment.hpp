// Environment models: circular orbit, gravity gradient [001 2.42], solar radiation pressure [001 2.43],
// residual dipole in a dipole field [001 2.44-2.45], aerodynamic drag with an exponential atmosphere
// [001 2.46], and scripted body-frame torque profiles. Every function is pure; Environment bundles them.
#pragma once

#include "sim/math.hpp"

#include <cstdint>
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
  /// State at the argument of latitude u given by (cos u, sin u).
  OrbitState at_cos_sin(double cu, double su) const;
  double radius() const { return radius_; }          //!< [m]
  double mean_motion() const { return n_; }          //!< [rad/s]
  double period() const { return 2.0 * kPi / n_; }   //!< [s]
  double speed() const { return radius_ * n_; }      //!< [m/s]
  const Vec3& p_hat() const { return p_hat_; }        //!< ascending-node direction (N)
  const Vec3& q_hat() const { return q_hat_; }        //!< in-plane, 90 deg ahead of p_hat (N)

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

/// cos and sin of theta(t) = theta0 + rate t, evaluated incrementally for the RK4 stage times: from the
/// last exact evaluation at t_ref (std::cos/std::sin of theta(t_ref)),
///   (cos, sin)(theta(t)) = rotation of (cos, sin)(theta(t_ref)) by delta = rate (t - t_ref),
/// cos/sin(delta) by their Taylor series to delta^10 / delta^9 (truncation < 1e-20 for |delta| <= kMaxDelta).
/// When |delta| > kMaxDelta (or on the first call) it re-synchronises exactly at t. Nothing accumulates from
/// call to call: each value is one rotation of an exact reference, so it differs from the exact evaluation
/// by rounding only (a few 1e-16 plus the rounding of theta itself; test EnvironmentTracker.*), for any
/// sequence of times (forward, backward, irregular). The result depends on the reference, hence on the
/// history of calls; the history is deterministic, so runs stay bit-reproducible.
class AngleTracker {
 public:
  static constexpr double kMaxDelta = 0.0625;  //!< [rad] re-sync threshold (2^-4)

  void eval(double theta0, double rate, double t, double& c, double& s);
  void reset() { valid_ = false; }
  std::int64_t resyncs() const { return resyncs_; }

 private:
  void resync(double theta0, double rate, double t);  //!< exact std::cos/std::sin at t, new reference

  bool valid_ = false;
  double t_ref_ = 0.0;
  double c_ref_ = 1.0;
  double s_ref_ = 0.0;
  std::int64_t resyncs_ = 0;
};

/// State of the incremental evaluation Environment::at(t, tracker): one AngleTracker per angle (argument of
/// latitude, Earth rotation, each sinusoid profile). Owned by the caller (the Plant), sized once by
/// Environment::tracker() so that at(t, tracker) does not allocate.
struct EnvironmentTracker {
  AngleTracker orbit;
  AngleTracker earth;
  std::vector<AngleTracker> profiles;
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
  /// torque(e, A_BN, J).total() without the breakdown (hot path of the RK4 stages; same terms, summed).
  Vec3 torque_total(const EnvironmentAtTime& e, const Mat3& A_BN, const Mat3& J) const;

  /// at(t) with the sin/cos of the orbit, Earth-rotation and profile angles from `trk` (AngleTracker): equal
  /// to at(t) up to rounding (bound and test: EnvironmentTracker.*). Every other term is computed as in at(t).
  EnvironmentAtTime at(double t, EnvironmentTracker& trk) const;
  /// A tracker sized for this environment.
  EnvironmentTracker tracker() const;

 private:
  EnvironmentParams p_;
  CircularOrbit orbit_;
  double rho_;  //!< [kg/m^3] density at the (constant) orbit altitude
  double srp_gain_ = 0.0;   //!< [N] -(Fs/c) A (1+r)
  double drag_gain_ = 0.0;  //!< [kg/s] -0.5 rho Cd A |v| (|v| constant on a circular orbit)
  std::vector<Profile> profiles_;  //!< with orbital periods resolved
  double tilt_sin_ = 0.0;   //!< sin(tilt) of the dipole axis
  double tilt_cos_ = 1.0;   //!< cos(tilt)
  double gg_gain_ = 0.0;    //!< [1/s^2] 3 mu / R^3 of the circular orbit
  double field_gain_ = 0.0; //!< [T] M / R^3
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

inline void AngleTracker::eval(double theta0, double rate, double t, double& c, double& s) {
  const double d = rate * (t - t_ref_);
  if (!valid_ || !(std::fabs(d) <= kMaxDelta)) {
    resync(theta0, rate, t);
    c = c_ref_;
    s = s_ref_;
    return;
  }
  const double d2 = d * d;
  // Taylor series in Horner form, coefficients 1/k! as constants; |d| <= 2^-4: the first omitted terms are
  // d^11/11! < 2e-21 (sin) and d^12/12! < 1e-23 (cos), far below the rounding of the result (1.1e-16).
  constexpr double s3 = -1.0 / 6.0;
  constexpr double s5 = 1.0 / 120.0;
  constexpr double s7 = -1.0 / 5040.0;
  constexpr double s9 = 1.0 / 362880.0;
  constexpr double c2 = -1.0 / 2.0;
  constexpr double c4 = 1.0 / 24.0;
  constexpr double c6 = -1.0 / 720.0;
  constexpr double c8 = 1.0 / 40320.0;
  constexpr double c10 = -1.0 / 3628800.0;
  const double sd = d + d * d2 * (s3 + d2 * (s5 + d2 * (s7 + d2 * s9)));
  const double cm1 = d2 * (c2 + d2 * (c4 + d2 * (c6 + d2 * (c8 + d2 * c10))));  // cos d - 1
  // cos(a + d) = cos a + (cos a (cos d - 1) - sin a sin d); sin(a + d) = sin a + (sin a (cos d - 1) + cos a sin d).
  c = c_ref_ + (c_ref_ * cm1 - s_ref_ * sd);
  s = s_ref_ + (s_ref_ * cm1 + c_ref_ * sd);
}

namespace detail {
// Scalar 3-vector helpers of the stage hot path (SSE2 Eigen code spends more instructions on shuffles).
inline void rotate(const Mat3& A, const Vec3& v, double& x, double& y, double& z) {
  x = A(0, 0) * v(0) + A(0, 1) * v(1) + A(0, 2) * v(2);
  y = A(1, 0) * v(0) + A(1, 1) * v(1) + A(1, 2) * v(2);
  z = A(2, 0) * v(0) + A(2, 1) * v(1) + A(2, 2) * v(2);
}
/// t += k (c x b)
inline void add_cross(const Vec3& c, double k, double bx, double by, double bz, double& tx, double& ty,
                      double& tz) {
  tx += k * (c(1) * bz - c(2) * by);
  ty += k * (c(2) * bx - c(0) * bz);
  tz += k * (c(0) * by - c(1) * bx);
}
}  // namespace detail

inline Vec3 Environment::torque_total(const EnvironmentAtTime& e, const Mat3& A_BN, const Mat3& J) const {
  double tx = e.profiles_B(0);
  double ty = e.profiles_B(1);
  double tz = e.profiles_B(2);
  double bx = 0.0;
  double by = 0.0;
  double bz = 0.0;
  if (p_.gravity_gradient) {
    detail::rotate(A_BN, e.r_hat_N, bx, by, bz);
    const double jx = J(0, 0) * bx + J(0, 1) * by + J(0, 2) * bz;
    const double jy = J(1, 0) * bx + J(1, 1) * by + J(1, 2) * bz;
    const double jz = J(2, 0) * bx + J(2, 1) * by + J(2, 2) * bz;
    tx += e.gg_gain * (by * jz - bz * jy);
    ty += e.gg_gain * (bz * jx - bx * jz);
    tz += e.gg_gain * (bx * jy - by * jx);
  }
  if (p_.srp.enabled && e.sunlit) {
    detail::rotate(A_BN, p_.sun_N, bx, by, bz);
    const Vec3& n = p_.srp.normal_B;
    const double cos_alpha = n(0) * bx + n(1) * by + n(2) * bz;
    if (cos_alpha > 0.0) {
      detail::add_cross(p_.srp.cp_minus_cg_B, srp_gain_ * cos_alpha, bx, by, bz, tx, ty, tz);
    }
  }
  if (p_.magnetic.enabled) {
    detail::rotate(A_BN, e.B_N, bx, by, bz);
    detail::add_cross(p_.magnetic.dipole_B, 1.0, bx, by, bz, tx, ty, tz);
  }
  if (p_.drag.enabled) {
    detail::rotate(A_BN, e.orbit.v_N, bx, by, bz);
    detail::add_cross(p_.drag.cp_minus_cg_B, drag_gain_, bx, by, bz, tx, ty, tz);
  }
  return Vec3(tx, ty, tz);
}

}  // namespace adcs::sim
