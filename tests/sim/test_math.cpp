// Quaternion algebra of the sim against [001 2.9-2.22] and hand-derived cases; RNG reproducibility.
#include "sim/math.hpp"

#include <gtest/gtest.h>

using namespace adcs::sim;

namespace {
Quat random_quat(Rng& r) {
  Quat q(r.normal(), r.normal(), r.normal(), r.normal());
  return q.normalized();
}
}  // namespace

TEST(Quat, AttitudeMatrixOfRotationAboutZ) {
  RecordProperty("req", "SIM-MATH-01");
  const double th = 0.3;
  const Mat3 A = attitude_matrix(quat_from_rotvec(Vec3(0, 0, th)));
  Mat3 ref;
  ref << std::cos(th), std::sin(th), 0, -std::sin(th), std::cos(th), 0, 0, 0, 1;
  EXPECT_LT((A - ref).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Quat, CompositionIsFirstQThenQp) {
  RecordProperty("req", "SIM-MATH-01");
  Rng r(7);
  for (int i = 0; i < 100; ++i) {
    const Quat q = random_quat(r);
    const Quat qp = random_quat(r);
    const Mat3 lhs = attitude_matrix(quat_mul(q, qp));
    const Mat3 rhs = attitude_matrix(qp) * attitude_matrix(q);
    EXPECT_LT((lhs - rhs).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(Quat, ConjugateIsInverseAndRotvecRoundTrips) {
  RecordProperty("req", "SIM-MATH-01");
  Rng r(8);
  for (int i = 0; i < 100; ++i) {
    const Quat q = random_quat(r);
    EXPECT_LT((quat_mul(q, quat_conj(q)) - quat_identity()).norm(), 1e-15);
    const Vec3 phi = quat_to_rotvec(q);
    const Quat back = quat_from_rotvec(phi);
    EXPECT_LT(std::min((back - q).norm(), (back + q).norm()), 1e-14);
  }
}

TEST(Quat, KinematicsMatchesBodyIncrement) {
  RecordProperty("req", "SIM-MATH-01");
  // q(t+dt) = q (x) dq(w dt) ([001 2.14-2.16]); its derivative is 0.5 Omega(w) q ([001 2.18]).
  Rng r(9);
  const Quat q = random_quat(r);
  const Vec3 w(0.1, -0.2, 0.3);
  const double h = 1e-6;
  const Quat fd = (quat_mul(q, quat_from_rotvec(w * h)) - quat_mul(q, quat_from_rotvec(-w * h))) / (2 * h);
  EXPECT_LT((fd - 0.5 * omega_matrix(w) * q).norm(), 1e-9);
}

TEST(Quat, SkewIsCrossProduct) {
  RecordProperty("req", "SIM-MATH-01");
  const Vec3 a(1, 2, 3);
  const Vec3 b(-4, 5, 0.5);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
}

TEST(Rng, SameSeedSameStreamDifferentSeedDifferent) {
  RecordProperty("req", "SIM-MATH-01");
  Rng a(42);
  Rng b(42);
  Rng c(43);
  int diff = 0;
  for (int i = 0; i < 1000; ++i) {
    const double x = a.normal();
    EXPECT_EQ(x, b.normal());
    diff += (x != c.normal()) ? 1 : 0;
  }
  EXPECT_EQ(diff, 1000);
}

TEST(Rng, NormalMomentsAndUniformRange) {
  RecordProperty("req", "SIM-MATH-01");
  Rng r(1);
  const int n = 200000;
  double s = 0.0;
  double s2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    s += x;
    s2 += x * x;
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
}
