// Disturbance magnitudes against the formulas of [001 2.42-2.46] for stated geometry, and Table 2.1.
#include "sim/environment.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace adcs::sim;

namespace {
const Mat3 kJ = Vec3(0.1521, 0.1521, 0.0375).asDiagonal();
const double kR = kEarthRadius + 700e3;
}  // namespace

TEST(Orbit, CircularRadiusPeriodInclination) {
  OrbitParams p;
  p.raan_rad = 0.4;
  const CircularOrbit o(p);
  EXPECT_NEAR(o.period(), 2 * kPi * std::sqrt(kR * kR * kR / kMuEarth), 1e-9);
  for (double t : {0.0, 100.0, 1234.5}) {
    const OrbitState s = o.at(t);
    EXPECT_NEAR(s.r_N.norm(), kR, 1e-6);
    EXPECT_NEAR(s.v_N.norm(), std::sqrt(kMuEarth / kR), 1e-9);
    EXPECT_NEAR(s.r_N.dot(s.v_N), 0.0, 1e-3);
    EXPECT_NEAR(s.r_N.cross(s.v_N).normalized()(2), std::cos(98.0 * kDeg), 1e-12);
  }
  EXPECT_LT((o.at(o.period()).r_N - o.at(0.0).r_N).norm(), 1e-6);
}

// [001 2.42]: tau_g = 3 mu / (2 R^3) |J_big - J_small| sin(2 theta), theta between z and nadir.
TEST(Disturbance, GravityGradientMatches242) {
  for (double th_deg : {10.0, 30.0, 45.0, 60.0}) {
    const double th = th_deg * kDeg;
    const Vec3 r_B = kR * Vec3(std::sin(th), 0.0, std::cos(th));
    const Vec3 tau = gravity_gradient_torque(kJ, r_B, kMuEarth);
    const double ref = 3 * kMuEarth / (2 * kR * kR * kR) * (0.1521 - 0.0375) * std::sin(2 * th);
    EXPECT_NEAR(tau.norm() / ref, 1.0, 1e-12);
    EXPECT_NEAR(tau(1), ref, 1e-12 * ref);  // about y
  }
  // Table 2.1 lists 1.9976e-7 N m at the worst angle (45 deg); our R = 7078 km gives 1.93e-7 (3.4 %).
  const Vec3 worst = gravity_gradient_torque(kJ, kR * Vec3(1, 0, 1).normalized(), kMuEarth);
  EXPECT_NEAR(worst.norm(), 1.9976e-7, 0.04 * 1.9976e-7);
}

// [001 2.43]: tau = Fs/c A (1+r) (c_ps - c_g) cos(alpha), arm perpendicular to the Sun line.
TEST(Disturbance, SolarPressureMatches243) {
  SrpParams p;
  p.enabled = true;
  p.area_m2 = 0.06;
  p.reflectance = 0.6;
  p.normal_B = Vec3::UnitX();
  p.cp_minus_cg_B = Vec3(0, 0, 0.2);
  for (double a_deg : {0.0, 30.0, 60.0}) {
    const double a = a_deg * kDeg;
    const Vec3 s_B(std::cos(a), std::sin(a), 0.0);
    const double ref = kSolarConstant / kSpeedOfLight * 0.06 * 1.6 * 0.2 * std::cos(a);
    EXPECT_NEAR(srp_torque(p, s_B, true).norm(), ref, 1e-12 * ref);
  }
  EXPECT_EQ(srp_torque(p, Vec3(-1, 0, 0), true).norm(), 0.0);  // back side not lit
  EXPECT_EQ(srp_torque(p, Vec3(1, 0, 0), false).norm(), 0.0);  // eclipse
  EXPECT_NEAR(srp_torque(p, Vec3(1, 0, 0), true).norm(), 8.7e-8, 0.01 * 8.7e-8);  // Table 2.1
}

TEST(Disturbance, CylindricalShadow) {
  const Vec3 s(1, 0, 0);
  EXPECT_TRUE(sunlit(Vec3(kR, 0, 0), s));
  EXPECT_FALSE(sunlit(Vec3(-kR, 0, 0), s));
  EXPECT_TRUE(sunlit(Vec3(-kR, 0, 0).normalized() * 0 + Vec3(-1000e3, kEarthRadius + 1.0, 0), s));
  EXPECT_FALSE(sunlit(Vec3(-1000e3, kEarthRadius - 1.0, 0), s));
}

// [001 2.44-2.45]: tau = D x B with |B| = 2M/R^3 at the pole and D perpendicular to B.
TEST(Disturbance, ResidualDipoleMatches244) {
  const Vec3 m_hat = dipole_axis(0.0, 0.0);
  const Vec3 B = dipole_field(Vec3(0, 0, kR), m_hat, kEarthDipole);
  EXPECT_NEAR(B.norm(), 2 * kEarthDipole / (kR * kR * kR), 1e-18);
  const Vec3 B_eq = dipole_field(Vec3(kR, 0, 0), m_hat, kEarthDipole);
  EXPECT_NEAR(B_eq.norm(), kEarthDipole / (kR * kR * kR), 1e-18);
  const Vec3 D(0.05, 0, 0);
  const double ref = 0.05 * 2 * kEarthDipole / (kR * kR * kR);
  EXPECT_NEAR(D.cross(B).norm(), ref, 1e-12 * ref);
  EXPECT_NEAR(ref, 2.25e-6, 0.01 * 2.25e-6);  // Table 2.1 with D = 0.05 A m^2
  const Vec3 tilted = dipole_axis(11.5 * kDeg, 3600.0);
  EXPECT_NEAR(tilted.norm(), 1.0, 1e-15);
  EXPECT_NEAR(tilted(2), -std::cos(11.5 * kDeg), 1e-15);
}

// [001 2.46]: tau = 0.5 rho Cd A V^2 (c_pa - c_g), arm perpendicular to the velocity.
TEST(Disturbance, DragMatches246) {
  DragParams p;
  p.enabled = true;
  p.cp_minus_cg_B = Vec3(0, 0, 0.2);
  const double rho = exponential_density(p, 700e3);
  EXPECT_DOUBLE_EQ(rho, 3.614e-14);
  EXPECT_NEAR(exponential_density(p, 700e3 + 88667.0), 3.614e-14 / std::exp(1.0), 1e-25);
  const double V = std::sqrt(kMuEarth / kR);
  const double ref = 0.5 * rho * 2.2 * 0.06 * V * V * 0.2;
  EXPECT_NEAR(drag_torque(p, rho, Vec3(V, 0, 0)).norm(), ref, 1e-12 * ref);
  EXPECT_NEAR(ref, 2.67e-8, 0.03 * 2.67e-8);  // Table 2.1
}

TEST(Disturbance, EnvironmentCombinesModelsInBodyFrame) {
  EnvironmentParams p;
  p.gravity_gradient = true;
  p.magnetic.enabled = true;
  p.magnetic.dipole_B = Vec3(0.05, 0, 0);
  const Environment env(p);
  const Mat3 A = attitude_matrix(quat_from_rotvec(Vec3(0.1, 0.2, -0.3)));
  const OrbitState o = env.orbit().at(500.0);
  const TorqueBreakdown tb = env.torque(500.0, A, kJ, o);
  EXPECT_LT((tb.gravity_gradient - gravity_gradient_torque(kJ, A * o.r_N, kMuEarth)).norm(), 1e-22);
  const Vec3 B = dipole_field(o.r_N, Vec3(0, 0, -1), kEarthDipole);
  EXPECT_LT((tb.magnetic - Vec3(0.05, 0, 0).cross(A * B)).norm(), 1e-22);
  const TorqueBreakdown tb2 = env.torque(env.at(500.0), A, kJ);
  EXPECT_LT((tb2.total() - tb.total()).norm(), 1e-22);
}

TEST(Disturbance, ScriptedProfiles) {
  Profile c;
  c.amplitude_Nm = Vec3(1e-5, 2e-5, 3e-5);
  EXPECT_EQ(profile_torque(c, 12.0), c.amplitude_Nm);
  Profile s;
  s.kind = ProfileKind::sinusoid;
  s.amplitude_Nm = Vec3(1e-5, 0, 0);
  s.period_s = 10.0;
  EXPECT_NEAR(profile_torque(s, 2.5)(0), 1e-5, 1e-20);
  EXPECT_NEAR(profile_torque(s, 7.5)(0), -1e-5, 1e-20);
  s.start_s = 5.0;
  s.end_s = 20.0;
  EXPECT_EQ(profile_torque(s, 2.5)(0), 0.0);
  EXPECT_EQ(profile_torque(s, 20.0)(0), 0.0);
  EnvironmentParams p;
  Profile o;
  o.kind = ProfileKind::orbital_sinusoid;
  o.amplitude_Nm = Vec3(0, 0, 5e-7);
  o.period_s = 0.0;
  p.profiles.push_back(o);
  const Environment env(p);
  const double T = env.orbit().period();
  EXPECT_NEAR(env.at(0.25 * T).profiles_B(2), 5e-7, 1e-18);
}
