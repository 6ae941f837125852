// Small math layer of the plant simulator: Eigen fixed-size aliases, quaternion algebra written for the
// sim (independent of the flight code in fsw/), and a bit-reproducible random number generator.
//
// Quaternion convention (docs/sim.md, Frames and conventions, [001 2.6-2.22]): q = [q1 q2 q3 q4], vector part first, scalar
// last, unit norm. A(q_BN) maps N components to B components, v_B = A(q_BN) v_N [001 2.9].
// Composition q'' = q (x) q' means "first q, then q'": A(q'') = A(q') A(q) [001 2.10-2.12].
#pragma once

#include <Eigen/Dense>

#include <cmath>
#include <cstdint>
#include <random>

namespace adcs::sim {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Quat = Eigen::Vector4d;  //!< [q1 q2 q3 q4], scalar last

constexpr int kMaxWheels = 4;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;  //!< [rad/deg]

/// Ordinary cross-product matrix S(v) of [001 2.22]: S(v) x = v x x.
inline Mat3 skew(const Vec3& v) {
  Mat3 s;
  s << 0.0, -v(2), v(1), v(2), 0.0, -v(0), -v(1), v(0), 0.0;
  return s;
}

inline Quat quat_identity() { return Quat(0.0, 0.0, 0.0, 1.0); }

/// Conjugate = inverse of a unit quaternion [001 2.13].
inline Quat quat_conj(const Quat& q) { return Quat(-q(0), -q(1), -q(2), q(3)); }

/// q (x) qp: first q, then qp, computed as the 4x4 matrix of qp in [001 2.12] times q.
inline Quat quat_mul(const Quat& q, const Quat& qp) {
  Mat4 m;
  m << qp(3), qp(2), -qp(1), qp(0),
      -qp(2), qp(3), qp(0), qp(1),
      qp(1), -qp(0), qp(3), qp(2),
      -qp(0), -qp(1), -qp(2), qp(3);
  return m * q;
}

/// Attitude matrix A(q) [001 2.9]: maps components in the reference frame to the rotated frame.
/// (q4^2 - |e|^2) I + 2 e e^T - 2 q4 S(e), written out element by element (hot path of the RK4 stages).
inline Mat3 attitude_matrix(const Quat& q) {
  const double q1 = q(0);
  const double q2 = q(1);
  const double q3 = q(2);
  const double q4 = q(3);
  const double d = q4 * q4 - (q1 * q1 + q2 * q2 + q3 * q3);
  const double x1 = 2.0 * q1;
  const double x2 = 2.0 * q2;
  const double x3 = 2.0 * q3;
  const double x4 = 2.0 * q4;
  Mat3 a;
  a << d + x1 * q1, x1 * q2 + x4 * q3, x1 * q3 - x4 * q2,
      x1 * q2 - x4 * q3, d + x2 * q2, x2 * q3 + x4 * q1,
      x1 * q3 + x4 * q2, x2 * q3 - x4 * q1, d + x3 * q3;
  return a;
}

/// Omega(w) of [001 2.17]; kinematics qdot = 0.5 Omega(w) q [001 2.18].
inline Mat4 omega_matrix(const Vec3& w) {
  Mat4 m;
  m << 0.0, w(2), -w(1), w(0),
      -w(2), 0.0, w(0), w(1),
      w(1), -w(0), 0.0, w(2),
      -w(0), -w(1), -w(2), 0.0;
  return m;
}

/// Quaternion of a frame rotation by |phi| about phi/|phi| (rotation vector phi, rad).
inline Quat quat_from_rotvec(const Vec3& phi) {
  const double a = phi.norm();
  if (a < 1e-300) {
    return quat_identity();
  }
  const double s = std::sin(0.5 * a) / a;
  return Quat(s * phi(0), s * phi(1), s * phi(2), std::cos(0.5 * a));
}

/// Rotation vector (rad) of q, shortest rotation (|angle| <= pi).
inline Vec3 quat_to_rotvec(const Quat& q_in) {
  const Quat q = (q_in(3) < 0.0) ? Quat(-q_in) : q_in;
  const Vec3 e = q.head<3>();
  const double s = e.norm();
  if (s < 1e-300) {
    return Vec3::Zero();
  }
  return (2.0 * std::atan2(s, q(3)) / s) * e;
}

/// Total rotation angle 2 acos(|q4|) (rad), computed robustly.
inline double quat_angle(const Quat& q) { return 2.0 * std::atan2(q.head<3>().norm(), std::fabs(q(3))); }

/// SplitMix64 step: derives independent sub-seeds from one scenario seed.
inline std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

/// Seeded generator. std::mt19937_64 is specified bit-exactly by the standard; the normal deviates use our
/// own Marsaglia polar method (std::normal_distribution is implementation-defined), so the same seed gives
/// the same stream on every standard library (bit-identical on the same libm).
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : eng_(seed) {}

  std::uint64_t next_u64() { return eng_(); }

  /// Uniform on [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(eng_() >> 11U) * 0x1.0p-53; }

  /// Standard normal deviate (mean 0, standard deviation 1).
  double normal();

 private:
  std::mt19937_64 eng_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace adcs::sim
