// Gyrostat dynamics and RK4: conservation laws, convergence order, closed-form wheel responses, limits,
// bias and failure modes.
#include "sim/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace adcs::sim;

namespace {

Mat3 asym_inertia() {
  Mat3 J;
  J << 0.20, 0.01, -0.02, 0.01, 0.15, 0.005, -0.02, 0.005, 0.05;
  return J;
}

PlantParams three_wheels(const Mat3& J, double js = 1e-3) {
  PlantParams p;
  p.inertia = J;
  p.n_wheels = 3;
  for (int i = 0; i < 3; ++i) {
    WheelParams& w = p.wheels[static_cast<std::size_t>(i)];
    w.axis_B = Vec3::Unit(i);
    w.spin_inertia = js;
    w.torque_max = 2e-3;
    w.momentum_max = 1.0;
  }
  return p;
}

double rel(double a, double b) { return std::fabs(a - b) / std::fabs(b); }

}  // namespace

// REQ: torque-free motion conserves inertial angular momentum and rotational energy (wheels locked) to 1e-10.
TEST(Dynamics, TorqueFreeLockedWheelsConserveMomentumAndEnergy1000s) {
  RecordProperty("req", "SIM-DYN-01");
  Plant pl(three_wheels(asym_inertia()));
  for (int i = 0; i < 3; ++i) {
    pl.set_condition(i, WheelCondition{WheelFailure::stuck, 0.0});
  }
  pl.set_rate(Vec3(0.1, -0.05, 0.2));
  const PlantDiagnostics d0 = pl.diagnostics();
  EXPECT_NEAR(d0.energy, 0.5 * pl.w_BN_B().dot(asym_inertia() * pl.w_BN_B()), 1e-16);
  const double dt = 0.005;
  for (int k = 0; k < 200000; ++k) {
    pl.step(k * dt, dt);
  }
  const PlantDiagnostics d1 = pl.diagnostics();
  EXPECT_LT((d1.H_N - d0.H_N).norm() / d0.H_N.norm(), 1e-10);
  EXPECT_LT(rel(d1.energy, d0.energy), 1e-10);
  EXPECT_NEAR(pl.q_BN().norm(), 1.0, 1e-15);
  EXPECT_GT((pl.w_BN_B() - Vec3(0.1, -0.05, 0.2)).norm(), 1e-3);  // it did tumble
}

TEST(Dynamics, FreeSpinningWheelsConserveMomentumAndEnergy1000s) {
  RecordProperty("req", "SIM-DYN-01");
  PlantParams p = three_wheels(asym_inertia());
  p.wheels[0].h0_Nms = 0.01;
  p.wheels[1].h0_Nms = -0.02;
  p.wheels[2].h0_Nms = 0.005;
  Plant pl(p);
  pl.set_rate(Vec3(0.05, 0.1, -0.1));
  const PlantDiagnostics d0 = pl.diagnostics();
  const double dt = 0.005;
  for (int k = 0; k < 200000; ++k) {
    pl.step(k * dt, dt);
  }
  const PlantDiagnostics d1 = pl.diagnostics();
  EXPECT_LT((d1.H_N - d0.H_N).norm() / d0.H_N.norm(), 1e-10);
  EXPECT_LT(rel(d1.energy, d0.energy), 1e-10);
  EXPECT_NEAR(pl.h(1), -0.02, 1e-15);  // no torque, no friction: wheel momentum constant
}

TEST(Dynamics, InternalTorquesConserveInertialMomentum) {
  RecordProperty("req", "SIM-DYN-01");
  Plant pl(three_wheels(asym_inertia()));
  pl.set_rate(Vec3(0.02, 0.03, -0.01));
  pl.set_command({{1e-3, -2e-3, 5e-4, 0.0}});
  const PlantDiagnostics d0 = pl.diagnostics();
  for (int k = 0; k < 10000; ++k) {
    pl.step(k * 1e-3, 1e-3);
  }
  EXPECT_LT((pl.diagnostics().H_N - d0.H_N).norm() / d0.H_N.norm(), 1e-11);
}

// REQ: RK4 error ratio ~16 when the step is halved.
TEST(Dynamics, Rk4FourthOrderConvergence) {
  RecordProperty("req", "SIM-DYN-01");
  auto run = [](double dt) {
    PlantParams p = three_wheels(asym_inertia());
    p.wheels[1].h0_Nms = 0.05;
    Plant pl(p);
    pl.set_rate(Vec3(0.8, -0.5, 1.2));
    const int n = static_cast<int>(std::lround(8.0 / dt));
    for (int k = 0; k < n; ++k) {
      pl.step(k * dt, dt);
    }
    return State(pl.state());
  };
  const State ref = run(0.0025);
  const double e1 = (run(0.08) - ref).norm();
  const double e2 = (run(0.04) - ref).norm();
  const double e3 = (run(0.02) - ref).norm();
  EXPECT_GT(e1 / e2, 14.0);
  EXPECT_LT(e1 / e2, 18.5);
  EXPECT_GT(e2 / e3, 14.0);
  EXPECT_LT(e2 / e3, 18.5);
}

// REQ: a constant wheel torque gives the closed-form spin-up.
TEST(Dynamics, ConstantTorqueClosedFormSpinUp) {
  RecordProperty("req", "SIM-DYN-01");
  PlantParams p = three_wheels(Mat3(Vec3(0.1521, 0.1521, 0.0375).asDiagonal()), 4.77e-5);
  Plant pl(p);
  const double tau = 1.5e-3;
  pl.set_command({{0.0, 0.0, tau, 0.0}});
  const double dt = 1e-3;
  for (int k = 0; k < 10000; ++k) {
    pl.step(k * dt, dt);
  }
  const double t = 10.0;
  EXPECT_NEAR(pl.h(2), tau * t, 1e-12 * tau * t);
  EXPECT_NEAR(pl.w_BN_B()(2), -tau * t / (0.0375 - 4.77e-5), 1e-13);
  EXPECT_NEAR(pl.wheel_speed(2), tau * t / 4.77e-5 + tau * t / (0.0375 - 4.77e-5), 1e-9);
  // Rotation about z only: q = [0 0 sin(theta/2) cos(theta/2)] with theta = -0.5 tau t^2 / Jz'.
  const double th = -0.5 * tau * t * t / (0.0375 - 4.77e-5);
  EXPECT_NEAR(pl.q_BN()(2), std::sin(0.5 * th), 1e-12);
  EXPECT_NEAR(pl.q_BN()(3), std::cos(0.5 * th), 1e-12);
}

TEST(Dynamics, MotorLagClosedForm) {
  RecordProperty("req", "SIM-DYN-01");
  PlantParams p = three_wheels(Mat3(Vec3(1.0, 1.0, 1.0).asDiagonal()));
  p.wheels[0].motor_tau_s = 0.2;
  Plant pl(p);
  const double tau = 1e-3;
  pl.set_command({{tau, 0.0, 0.0, 0.0}});
  for (int k = 0; k < 1000; ++k) {
    pl.step(k * 1e-3, 1e-3);
  }
  const double t = 1.0;
  EXPECT_NEAR(pl.h(0), tau * (t - 0.2 * (1.0 - std::exp(-t / 0.2))), 1e-14);
  EXPECT_NEAR(pl.motor_torque(0), tau * (1.0 - std::exp(-t / 0.2)), 1e-13);
}

TEST(Dynamics, TorqueLimitClipsCommand) {
  RecordProperty("req", "SIM-DYN-01");
  Plant pl(three_wheels(asym_inertia()));
  pl.set_command({{5e-3, -7e-3, 1e-4, 0.0}});
  EXPECT_DOUBLE_EQ(pl.command()[0], 2e-3);
  EXPECT_DOUBLE_EQ(pl.command()[1], -2e-3);
  EXPECT_DOUBLE_EQ(pl.command()[2], 1e-4);
  const auto hd = pl.hdot(0.0);
  EXPECT_DOUBLE_EQ(hd[0], 2e-3);
  EXPECT_DOUBLE_EQ(hd[1], -2e-3);
}

TEST(Dynamics, MomentumLimitStopsSpinUp) {
  RecordProperty("req", "SIM-DYN-01");
  PlantParams p = three_wheels(asym_inertia());
  p.wheels[0].momentum_max = 3e-3;
  Plant pl(p);
  pl.set_command({{2e-3, 0.0, 0.0, 0.0}});
  for (int k = 0; k < 3000; ++k) {
    pl.step(k * 1e-3, 1e-3);
  }
  EXPECT_GE(pl.h(0), 3e-3);
  EXPECT_LT(pl.h(0), 3e-3 + 2e-3 * 1e-3 + 1e-15);  // overshoot at most one step
  EXPECT_DOUBLE_EQ(pl.hdot(3.0)[0], 0.0);
  pl.set_command({{-2e-3, 0.0, 0.0, 0.0}});  // away from the limit is allowed
  EXPECT_DOUBLE_EQ(pl.hdot(3.0)[0], -2e-3);
}

TEST(Dynamics, BiasAddsToDriveTorque) {
  RecordProperty("req", "SIM-DYN-01");
  Plant pl(three_wheels(asym_inertia()));
  pl.set_condition(1, WheelCondition{WheelFailure::none, 4e-4});
  pl.set_command({{0.0, 1e-3, 0.0, 0.0}});
  EXPECT_NEAR(pl.hdot(0.0)[1], 1.4e-3, 1e-18);
  EXPECT_NEAR(pl.hdot(0.0)[0], 0.0, 1e-18);
}

TEST(Dynamics, NoTorqueFailureIgnoresCommandFrictionRemains) {
  RecordProperty("req", "SIM-DYN-01");
  PlantParams p = three_wheels(asym_inertia());
  p.wheels[0].viscous_Nms = 1e-6;
  p.wheels[0].h0_Nms = 0.01;
  Plant pl(p);
  pl.set_condition(0, WheelCondition{WheelFailure::no_torque, 4e-4});
  pl.set_command({{2e-3, 0.0, 0.0, 0.0}});
  const double rel_speed = pl.wheel_speed(0);
  EXPECT_NEAR(pl.hdot(0.0)[0], -1e-6 * rel_speed, 1e-18);
}

TEST(Dynamics, CoulombFrictionOpposesRelativeSpeed) {
  RecordProperty("req", "SIM-DYN-01");
  PlantParams p = three_wheels(asym_inertia());
  p.wheels[2].coulomb_Nm = 1e-5;
  p.wheels[2].h0_Nms = -0.01;
  Plant pl(p);
  EXPECT_DOUBLE_EQ(pl.hdot(0.0)[2], 1e-5);
}

TEST(Dynamics, StuckWheelSeizesConservingMomentum) {
  RecordProperty("req", "SIM-DYN-01");
  PlantParams p = three_wheels(asym_inertia());
  p.wheels[2].h0_Nms = 0.01;
  Plant pl(p);
  pl.set_rate(Vec3(0.01, 0.0, 0.0));
  const PlantDiagnostics d0 = pl.diagnostics();
  pl.set_condition(2, WheelCondition{WheelFailure::stuck, 0.0});
  EXPECT_NEAR(pl.wheel_speed(2), 0.0, 1e-12);
  EXPECT_LT((pl.diagnostics().H_N - d0.H_N).norm(), 1e-15);
  pl.set_command({{0.0, 0.0, 2e-3, 0.0}});  // a stuck wheel does not respond
  for (int k = 0; k < 1000; ++k) {
    pl.step(k * 1e-3, 1e-3);
  }
  EXPECT_NEAR(pl.wheel_speed(2), 0.0, 1e-12);
  EXPECT_LT((pl.diagnostics().H_N - d0.H_N).norm() / d0.H_N.norm(), 1e-12);
  // The body took the rotor momentum: about z it now spins at roughly 0.01 / Jzz.
  EXPECT_GT(std::fabs(pl.w_BN_B()(2)), 0.1);
}

namespace {

// UYS-1-like plant with every environment model on (as scenarios/uys1_bench_env.toml).
PlantParams env_plant() {
  PlantParams p = three_wheels(Vec3(0.1521, 0.1521, 0.0375).asDiagonal(), 4.77e-5);
  for (int i = 0; i < 3; ++i) {
    p.wheels[static_cast<std::size_t>(i)].momentum_max = 30e-3;
  }
  EnvironmentParams& e = p.environment;
  e.gravity_gradient = true;
  e.srp.enabled = true;
  e.srp.cp_minus_cg_B = Vec3(0.0, 0.0, 0.2);
  e.magnetic.enabled = true;
  e.magnetic.dipole_B = Vec3(0.05, 0.0, 0.0);
  e.magnetic.tilt_rad = 11.5 * kDeg;
  e.drag.enabled = true;
  e.drag.cp_minus_cg_B = Vec3(0.0, 0.0, 0.2);
  Profile o;
  o.kind = ProfileKind::orbital_sinusoid;
  o.amplitude_Nm = Vec3(5e-7, 5e-7, 5e-7);
  o.period_s = 0.0;
  e.profiles.push_back(o);
  return p;
}

}  // namespace

// Plant::step (incremental environment, scalar stage derivative) against a plain RK4 of derivative(t, x), which
// evaluates the exact closed-form environment at every stage: same trajectory to rounding over 300 s.
TEST(Dynamics, StepMatchesRk4WithExactEnvironment) {
  RecordProperty("req", "SIM-DYN-01");
  Plant pl(env_plant());
  pl.set_attitude(quat_from_rotvec(Vec3(0.3, -0.5, 1.0)));
  pl.set_rate(Vec3(0.01, 0.035, -0.02));
  pl.set_command({{1e-4, -1e-4, 5e-5, 0.0}});
  const double dt = 0.01;
  State x = pl.state();
  for (int k = 0; k < 30000; ++k) {
    const double t = k * dt;
    const State k1 = pl.derivative(t, x);
    const State k2 = pl.derivative(t + 0.5 * dt, x + 0.5 * dt * k1);
    const State k3 = pl.derivative(t + 0.5 * dt, x + 0.5 * dt * k2);
    const State k4 = pl.derivative(t + dt, x + dt * k3);
    x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    x.head<4>().normalize();
    pl.step(t, dt);
  }
  const double dq = (pl.state().head<4>() - x.head<4>()).norm();
  const double dw = (pl.state().segment<3>(4) - x.segment<3>(4)).norm() / x.segment<3>(4).norm();
  const double dh = (pl.state().segment<3>(7) - x.segment<3>(7)).norm() / x.segment<3>(7).norm();
  std::printf("300 s at 10 ms: |dq| %.2e, |dw|/|w| %.2e, |dh|/|h| %.2e\n", dq, dw, dh);
  EXPECT_LT(dq, 1e-11);
  EXPECT_LT(dw, 1e-11);
  EXPECT_LT(dh, 1e-11);
}

// The scalar stage derivative against the vector form of the gyrostat equations (docs/sim.md, Dynamics),
// with friction, motor lag, bias, a no-torque wheel and external torques.
TEST(Dynamics, DerivativeMatchesVectorForm) {
  RecordProperty("req", "SIM-DYN-01");
  PlantParams p = env_plant();
  p.inertia = asym_inertia();
  p.n_wheels = 4;
  p.wheels[3].axis_B = Vec3(1.0, 1.0, 1.0).normalized();
  p.wheels[3].spin_inertia = 2e-4;
  p.wheels[3].momentum_max = 1.0;
  p.wheels[3].torque_max = 2e-3;
  p.wheels[1].coulomb_Nm = 1e-5;
  p.wheels[1].viscous_Nms = 2e-6;
  p.wheels[2].motor_tau_s = 0.05;
  Plant pl(p);
  pl.set_condition(0, WheelCondition{WheelFailure::none, 3e-4});
  pl.set_condition(3, WheelCondition{WheelFailure::no_torque, 0.0});
  pl.set_command({{1e-3, -5e-4, 2e-3, 1e-3}});
  State x = State::Zero();
  x.head<4>() = quat_from_rotvec(Vec3(0.4, 0.1, -0.7));
  x.segment<3>(4) = Vec3(0.02, -0.03, 0.05);
  x.segment<4>(7) = Vec4(1e-3, -2e-3, 5e-3, 1e-2);
  x.segment<4>(11) = Vec4(1e-3, -5e-4, 1e-3, 0.0);
  const double t = 1234.5;
  const State dx = pl.derivative(t, x);
  // Vector form.
  const Quat q = x.head<4>();
  const Vec3 w = x.segment<3>(4);
  Mat3 Jw = p.inertia;
  Vec3 H = Vec3::Zero();
  Vec3 u = Vec3::Zero();
  Vec4 hdot = Vec4::Zero();
  const double drive[4] = {x(11) + 3e-4, x(12), x(13), 0.0};
  for (int i = 0; i < 4; ++i) {
    const WheelParams& wp = p.wheels[static_cast<std::size_t>(i)];
    const Vec3 a = wp.axis_B.normalized();
    Jw -= wp.spin_inertia * a * a.transpose();
    const double rel = x(7 + i) / wp.spin_inertia - a.dot(w);
    hdot(i) = drive[i] - (wp.coulomb_Nm * (rel > 0 ? 1.0 : -1.0) + wp.viscous_Nms * rel);
    H += a * x(7 + i);
    u -= a * hdot(i);
  }
  const Vec3 tau = pl.environment().torque(pl.environment().at(t), attitude_matrix(q), p.inertia).total();
  const Vec3 wdot = Jw.inverse() * (-w.cross(Jw * w + H) + u + tau);
  const Quat qdot = 0.5 * omega_matrix(w) * q;
  EXPECT_LT((dx.head<4>() - qdot).norm(), 1e-15 * qdot.norm());
  EXPECT_LT((dx.segment<3>(4) - wdot).norm(), 1e-13 * wdot.norm());
  EXPECT_LT((dx.segment<4>(7) - hdot).norm(), 1e-15 * hdot.norm());
  EXPECT_NEAR(dx(13), (2e-3 - x(13)) / 0.05, 1e-15);
  EXPECT_EQ(dx(11), 0.0);  // no lag: m follows the command
}
