// Disturbance magnitudes against the formulas of [001 2.42-2.46] for stated geometry, and Table 2.1.
#include "sim/environment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace adcs::sim;

namespace {
const Mat3 kJ = Vec3(0.1521, 0.1521, 0.0375).asDiagonal();
const double kR = kEarthRadius + 700e3;
}  // namespace

TEST(Orbit, CircularRadiusPeriodInclination) {
  RecordProperty("req", "SIM-ENV-01");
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
  RecordProperty("req", "SIM-ENV-01");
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
  RecordProperty("req", "SIM-ENV-01");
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
  RecordProperty("req", "SIM-ENV-01");
  const Vec3 s(1, 0, 0);
  EXPECT_TRUE(sunlit(Vec3(kR, 0, 0), s));
  EXPECT_FALSE(sunlit(Vec3(-kR, 0, 0), s));
  EXPECT_TRUE(sunlit(Vec3(-kR, 0, 0).normalized() * 0 + Vec3(-1000e3, kEarthRadius + 1.0, 0), s));
  EXPECT_FALSE(sunlit(Vec3(-1000e3, kEarthRadius - 1.0, 0), s));
}

// [001 2.44-2.45]: tau = D x B with |B| = 2M/R^3 at the pole and D perpendicular to B.
TEST(Disturbance, ResidualDipoleMatches244) {
  RecordProperty("req", "SIM-ENV-01");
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
  RecordProperty("req", "SIM-ENV-01");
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
  RecordProperty("req", "SIM-ENV-01");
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
  RecordProperty("req", "SIM-ENV-01");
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

// ---- Incremental evaluation (AngleTracker, Environment::at(t, tracker)) against the exact at(t) ----

namespace {

// Every environment model of scenarios/uys1_bench_env.toml plus a 10 s sinusoid (fast angle: re-syncs often)
// and a non-zero RAAN / initial argument of latitude.
EnvironmentParams all_models() {
  EnvironmentParams p;
  p.orbit.raan_rad = 0.7;
  p.orbit.arg_lat0_rad = -1.1;
  p.sun_N = Vec3(1.0, 0.0, 0.0);
  p.gravity_gradient = true;
  p.srp.enabled = true;
  p.srp.cp_minus_cg_B = Vec3(0.0, 0.0, 0.2);
  p.magnetic.enabled = true;
  p.magnetic.dipole_B = Vec3(0.05, 0.0, 0.0);
  p.magnetic.tilt_rad = 11.5 * kDeg;
  p.drag.enabled = true;
  p.drag.cp_minus_cg_B = Vec3(0.0, 0.0, 0.2);
  Profile o;
  o.kind = ProfileKind::orbital_sinusoid;
  o.amplitude_Nm = Vec3(5e-7, 5e-7, 5e-7);
  o.period_s = 0.0;
  p.profiles.push_back(o);
  Profile s;
  s.kind = ProfileKind::sinusoid;
  s.amplitude_Nm = Vec3(1e-5, -1e-5, 1e-5);
  s.period_s = 10.0;
  s.phase_rad = 0.3;
  p.profiles.push_back(s);
  Profile c;
  c.amplitude_Nm = Vec3(1e-5, 1e-5, 1e-5);
  c.start_s = 100.0;
  p.profiles.push_back(c);
  return p;
}

struct MaxErr {
  double r_hat = 0.0, r = 0.0, v = 0.0, gg = 0.0, B = 0.0, prof = 0.0, tau = 0.0;
  long sunlit_mismatch = 0;
  long lit = 0;
  long n = 0;
};

void compare(const Environment& env, const EnvironmentAtTime& a, const EnvironmentAtTime& x, const Mat3& A,
             MaxErr& m) {
  m.r_hat = std::max(m.r_hat, (a.r_hat_N - x.r_hat_N).norm());
  m.r = std::max(m.r, (a.orbit.r_N - x.orbit.r_N).norm() / x.orbit.r_N.norm());
  m.v = std::max(m.v, (a.orbit.v_N - x.orbit.v_N).norm() / x.orbit.v_N.norm());
  m.gg = std::max(m.gg, std::fabs(a.gg_gain - x.gg_gain) / x.gg_gain);
  m.B = std::max(m.B, (a.B_N - x.B_N).norm() / x.B_N.norm());
  m.prof = std::max(m.prof, (a.profiles_B - x.profiles_B).norm());
  // attitude-dependent part (the profiles are checked above)
  const Vec3 tx = env.torque(x, A, kJ).total() - x.profiles_B;
  m.tau = std::max(m.tau, (env.torque_total(a, A, kJ) - a.profiles_B - tx).norm() / tx.norm());
  m.sunlit_mismatch += (a.sunlit != x.sunlit) ? 1 : 0;
  m.lit += x.sunlit ? 1 : 0;
  ++m.n;
}

// The RK4 stage-time sequence of Plant::step: t, t + dt/2, t + dt, with t = k dt.
MaxErr run_stage_times(const Environment& env, double dt, double horizon, EnvironmentTracker& trk) {
  MaxErr m;
  const Mat3 A = attitude_matrix(quat_from_rotvec(Vec3(0.3, -0.2, 1.1)));
  const long n = std::lround(horizon / dt);
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    for (double tt : {t, t + 0.5 * dt}) {
      compare(env, env.at(tt, trk), env.at(tt), A, m);
    }
  }
  return m;
}

// Stated bound of one AngleTracker value against std::cos/std::sin of the exactly evaluated angle theta:
// 4e-16 (series truncation < 2e-21, rounding of the rotation) + 4 ulp-units of theta (the reference angle and
// the exact evaluation each round theta0 + rate t differently; this term is the exact code's own rounding).
double angle_bound(double theta_max) { return 4e-16 + 4.0 * std::ldexp(1.0, -52) * theta_max; }

void expect_within_bounds(const Environment& env, const MaxErr& m, double horizon) {
  const EnvironmentParams& p = env.params();
  const double e_orb = angle_bound(std::fabs(p.orbit.arg_lat0_rad) + env.orbit().mean_motion() * horizon);
  const double e_earth = angle_bound(kEarthRate * horizon);
  double prof = 0.0;
  for (const Profile& pr : p.profiles) {
    if (pr.kind != ProfileKind::constant) {
      const double period = pr.period_s > 0.0 ? pr.period_s : env.orbit().period();
      prof += pr.amplitude_Nm.norm() * angle_bound(std::fabs(pr.phase_rad) + 2.0 * kPi * horizon / period);
    }
  }
  EXPECT_LT(m.r_hat, 2.0 * e_orb + 1e-15);
  EXPECT_LT(m.r, 2.0 * e_orb + 1e-15);
  EXPECT_LT(m.v, 2.0 * e_orb + 1e-15);
  EXPECT_LT(m.gg, 2e-15);  // 3 mu / R^3 vs 3 mu / |r|^3
  EXPECT_LT(m.B, 4.0 * (e_orb + e_earth) + 2e-15);
  EXPECT_LT(m.prof, prof + 1e-21);
  EXPECT_LT(m.tau, 1e-13);
  EXPECT_EQ(m.sunlit_mismatch, 0);
  std::printf("%ld calls over %.0f s: max |d r_hat| %.2e, rel r %.2e v %.2e gg %.2e B %.2e (bound %.2e), "
              "profiles %.2e N m (bound %.2e), attitude torques rel %.2e\n",
              m.n, horizon, m.r_hat, m.r, m.v, m.gg, m.B, 4.0 * (e_orb + e_earth) + 2e-15, m.prof, prof + 1e-21,
              m.tau);
}

}  // namespace

// REQ (benchmark approximation bound): over one full orbit of RK4 stage times the incrementally evaluated
// environment equals the exact closed forms to rounding (angle_bound above: ~1e-15 for the orbit angles,
// 1e-12 of the amplitude for a 10 s sinusoid after 5900 s, which is the exact code's own argument rounding),
// attitude-dependent torques within 1e-13 relative, the same eclipse flags. Stage spacing 50 ms keeps the
// Debug run short; the bound does not depend on it (one rotation from an exact reference, |delta| <= 2^-4).
TEST(EnvironmentTracker, MatchesExactOverOneOrbit) {
  RecordProperty("req", "SIM-ENV-01");
  const Environment env(all_models());
  EnvironmentTracker trk = env.tracker();
  const double T = env.orbit().period();
  const MaxErr m = run_stage_times(env, 0.1, T, trk);
  expect_within_bounds(env, m, T);
  EXPECT_GT(m.lit, 0);
  EXPECT_LT(m.lit, m.n);  // the orbit crosses the shadow
  // Re-syncs: the orbit angle every 2^-4 rad (~59 s), the 10 s sinusoid every 2^-4 / (2 pi / 10) ~ 0.1 s.
  EXPECT_LT(trk.orbit.resyncs(), static_cast<std::int64_t>(T * env.orbit().mean_motion() / 0.0625) + 2);
  EXPECT_LE(trk.profiles[1].resyncs(), static_cast<std::int64_t>(T / 0.05) + 2);
  std::printf("resyncs over one orbit: orbit %lld, earth %lld, 10 s sinusoid %lld\n",
              static_cast<long long>(trk.orbit.resyncs()), static_cast<long long>(trk.earth.resyncs()),
              static_cast<long long>(trk.profiles[1].resyncs()));
}

// The 1 ms RK4 step of the shipped scenarios (stage spacing 0.5 ms).
TEST(EnvironmentTracker, MatchesExactAtOneMillisecondSteps) {
  RecordProperty("req", "SIM-ENV-01");
  const Environment env(all_models());
  EnvironmentTracker trk = env.tracker();
  const MaxErr m = run_stage_times(env, 0.001, 30.0, trk);
  expect_within_bounds(env, m, 30.0);
}

// No error accumulates: the value depends on one rotation from an exact reference, so irregular, backward and
// far-apart times are as accurate as the regular sequence; a long horizon (1e6 s) stays at rounding level
// relative to the exact evaluation (whose own argument rounding, ulp(n t), then dominates).
TEST(EnvironmentTracker, AngleTrackerAnySequenceOfTimes) {
  RecordProperty("req", "SIM-ENV-01");
  AngleTracker a;
  const double rate = 1.0e-3;
  const double th0 = 0.4;
  double c = 0.0;
  double s = 0.0;
  double worst = 0.0;
  Rng rng(7);
  double t = 0.0;
  for (int i = 0; i < 200000; ++i) {
    t += (rng.uniform() - 0.3) * 2.0;  // mostly forward, sometimes backward, irregular
    a.eval(th0, rate, t, c, s);
    worst = std::max(worst, std::hypot(c - std::cos(th0 + rate * t), s - std::sin(th0 + rate * t)));
  }
  EXPECT_LT(worst, 4e-16 + 4.0 * std::ldexp(1.0, -52) * std::fabs(th0 + rate * t));
  // Far jumps re-sync exactly.
  const std::int64_t before = a.resyncs();
  a.eval(th0, rate, t + 1e6, c, s);
  EXPECT_EQ(a.resyncs(), before + 1);
  EXPECT_EQ(c, std::cos(th0 + rate * (t + 1e6)));
  EXPECT_EQ(s, std::sin(th0 + rate * (t + 1e6)));
  // A long regular run at a large angle: still one rotation from an exact reference.
  AngleTracker b;
  worst = 0.0;
  for (long k = 0; k < 200000; ++k) {
    const double tt = 1e6 + 0.0005 * static_cast<double>(k);
    b.eval(th0, rate, tt, c, s);
    worst = std::max(worst, std::hypot(c - std::cos(th0 + rate * tt), s - std::sin(th0 + rate * tt)));
  }
  EXPECT_LT(worst, 4e-16 + 4.0 * std::ldexp(1.0, -52) * (th0 + rate * 1.0001e6));
}

TEST(EnvironmentTracker, TorqueTotalEqualsBreakdownSum) {
  RecordProperty("req", "SIM-ENV-01");
  const Environment env(all_models());
  for (double t : {0.0, 1000.0, 2500.0, 4000.0}) {
    const EnvironmentAtTime e = env.at(t);
    for (const Vec3& phi : {Vec3(0.1, 0.2, -0.3), Vec3(2.0, -1.0, 0.5), Vec3(0.0, 3.0, 0.0)}) {
      const Mat3 A = attitude_matrix(quat_from_rotvec(phi));
      const Vec3 ref = env.torque(e, A, kJ).total();
      EXPECT_LT((env.torque_total(e, A, kJ) - ref).norm(), 1e-15 * ref.norm()) << t;
    }
  }
}
