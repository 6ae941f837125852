// Simulation driver: lockstep timing, command hold, fault timing, star-tracker sampling and latency,
// bit-reproducibility from the seed.
#include "sim/scenario.hpp"
#include "sim/simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

using namespace adcs::sim;

namespace {

const std::string kData = ADCS_SIM_TEST_DATA;
const std::string kScen = ADCS_SCENARIO_DIR;

std::vector<double> record(Scenario sc, int steps) {
  Simulation sim(sc);
  std::vector<double> out;
  WheelCommand cmd;
  for (int k = 0; k < steps; ++k) {
    const SensorFrame& s = sim.sensors();
    for (int i = 0; i < 4; ++i) {
      out.push_back(s.star.q_BN(i));
    }
    for (int i = 0; i < 3; ++i) {
      out.push_back(s.star.w_BN_B(i));
    }
    // A simple rate-damping loop on the measurements so that the truth depends on the noise.
    for (std::size_t i = 0; i < 3; ++i) {
      cmd.torque_Nm[i] = 0.05 * s.star.w_BN_B(static_cast<int>(i));
    }
    sim.apply_command(cmd);
    sim.advance();
    const TruthState t = sim.truth();
    for (int i = 0; i < 4; ++i) {
      out.push_back(t.q_BN(i));
    }
    for (int i = 0; i < 3; ++i) {
      out.push_back(t.w_BN_B(i));
      out.push_back(t.h_Nms[static_cast<std::size_t>(i)]);
    }
  }
  return out;
}

}  // namespace

// REQ: same seed -> bit-identical trajectory.
TEST(Simulation, SameSeedBitIdenticalDifferentSeedDiffers) {
  RecordProperty("req", "SIM-RUN-01");
  const Scenario sc = load_scenario(kScen + "/uys1_bench_env.toml");
  const std::vector<double> a = record(sc, 500);
  const std::vector<double> b = record(sc, 500);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  Scenario other = sc;
  other.seed = sc.seed + 1;
  const std::vector<double> c = record(other, 500);
  EXPECT_NE(std::memcmp(a.data(), c.data(), a.size() * sizeof(double)), 0);
}

TEST(Simulation, CommandHeldOverFswPeriodAndFaultAtTime) {
  RecordProperty("req", "SIM-RUN-01");
  Scenario sc = load_scenario(kData + "/minimal.toml");
  sc.wheel_faults.push_back(WheelFaultEvent{0, 0.055, WheelFailure::no_torque});
  Simulation sim(sc);
  WheelCommand cmd;
  cmd.torque_Nm[0] = 1e-3;
  for (int k = 0; k < 5; ++k) {
    sim.apply_command(cmd);
    sim.advance();
  }
  EXPECT_EQ(sim.step(), 5);
  EXPECT_DOUBLE_EQ(sim.time(), 0.05);
  EXPECT_NEAR(sim.truth().h_Nms[0], 1e-3 * 0.05, 1e-17);
  sim.apply_command(cmd);
  sim.advance();  // the failure at 0.055 s cuts the torque after 5 of the 10 sub-steps
  EXPECT_NEAR(sim.truth().h_Nms[0], 1e-3 * 0.055, 1e-17);
  sim.apply_command(cmd);
  sim.advance();
  EXPECT_NEAR(sim.truth().h_Nms[0], 1e-3 * 0.055, 1e-17);
  cmd.enabled[0] = false;
  EXPECT_NO_THROW(sim.apply_command(cmd));
}

// The star tracker's rate and latency: a sample every `every` steps, each the truth of `lag` steps before (fewer
// while the run is younger than that). At 2 Hz with 3 steps of latency, and at every step (100 Hz) with 7, where the
// latency history (a ring of lag + 1 entries) wraps every 8 steps.
TEST(Simulation, StarTrackerRateAndLatency) {
  RecordProperty("req", "SIM-RUN-01");
  struct Case { double duration_s, rate_hz, latency_s; std::int64_t every, lag; int samples; };
  for (const Case& c : {Case{2.0, 2.0, 0.03, 50, 3, 4}, Case{0.5, 100.0, 0.07, 1, 7, 50}}) {
    Scenario sc = load_scenario(kData + "/minimal.toml");
    sc.duration_s = c.duration_s;
    sc.star_tracker.rate_hz = c.rate_hz;
    sc.star_tracker.noise_enabled = false;
    sc.star_tracker.latency_s = c.latency_s;
    sc.w0_BN_B = Vec3(0.0, 0.0, 0.1);
    Simulation sim(sc);
    std::vector<Quat> truth;
    int samples = 0;
    while (!sim.done()) {
      truth.push_back(sim.truth().q_BN);
      const SensorFrame& s = sim.sensors();
      const SensorFrame& again = sim.sensors();  // idempotent
      EXPECT_EQ(&s, &again);
      const std::int64_t k = sim.step();
      EXPECT_EQ(s.new_star_sample, k % c.every == 0) << c.rate_hz << " Hz, step " << k;
      if (s.new_star_sample) {
        ++samples;
        const std::int64_t lag = std::min<std::int64_t>(c.lag, k);
        EXPECT_NEAR(s.star.sample_time_s, (k - lag) * 0.01, 1e-12) << c.rate_hz << " Hz, step " << k;
        EXPECT_LT((s.star.q_BN - truth[static_cast<std::size_t>(k - lag)]).norm(), 1e-14)
            << c.rate_hz << " Hz, step " << k;
      } else {
        EXPECT_EQ(s.star.sample_step, (k / c.every) * c.every);
      }
      sim.advance();
    }
    EXPECT_EQ(samples, c.samples) << c.rate_hz << " Hz";
  }
}

TEST(Simulation, ScriptedOutageReportsSunBlind) {
  RecordProperty("req", "SIM-RUN-01");
  Scenario sc = load_scenario(kData + "/minimal.toml");
  sc.star_tracker.rate_hz = 100.0;
  sc.star_tracker.outages.push_back(TimeWindow{0.2, 0.3});
  Simulation sim(sc);
  while (!sim.done()) {
    const SensorFrame& s = sim.sensors();
    const bool in = sim.time() >= 0.2 - 1e-12 && sim.time() < 0.3 - 1e-12;
    EXPECT_EQ(s.star.status == StarTrackerStatus::sun_blind, in) << sim.time();
    sim.advance();
  }
}

TEST(Simulation, CbersOpenLoopConservesInertialMomentum) {
  RecordProperty("req", "SIM-RUN-01");
  const Scenario sc = load_scenario(kScen + "/cbers4_open_loop.toml");
  Simulation sim(sc);
  const Vec3 H0 = sim.truth().H_N;
  WheelCommand cmd;
  cmd.torque_Nm = {{12.0, 12.0, 12.0, 0.0}};
  while (!sim.done()) {
    sim.apply_command(cmd);
    sim.advance();
  }
  EXPECT_LT((sim.truth().H_N - H0).norm() / H0.norm(), 1e-12);
  EXPECT_NEAR(sim.truth().h_Nms[0], 10.0 + 12.0 * 2.0, 1e-9);
}

// docs/icd.md wheel_tach_t.h_Nms: the absolute axial momentum Js (Omega + a.w) (the truth's h, which the FSW's
// momentum limit needs), not Js * relative speed; carries the tachometer's speed error.
TEST(Simulation, TachReportsAbsoluteAxialMomentum) {
  RecordProperty("req", "SIM-RUN-01");
  Scenario sc = load_scenario(kScen + "/uys1_bench_env.toml");
  sc.duration_s = 2.0;
  sc.w0_BN_B = Vec3(0.03, 0.5, -0.2);  // a large body rate makes Js a.w visible
  {
    Simulation sim(sc);
    WheelCommand cmd;
    cmd.torque_Nm = {{1e-3, -1e-3, 5e-4, 0.0}};
    while (!sim.done()) {
      const SensorFrame& s = sim.sensors();
      const TruthState t = sim.truth();
      for (std::size_t i = 0; i < 3; ++i) {
        const double js = sc.plant.wheels[i].spin_inertia;
        EXPECT_EQ(s.tach.h_Nms[i], t.h_Nms[i]);  // no noise, no quantum: exactly the truth h
        EXPECT_NEAR(s.tach.speed_rad_s[i], t.speed_rad_s[i], 0.0);
        // and not Js * relative speed (the difference is Js a.w)
        const double ajw = js * sc.plant.wheels[i].axis_B.dot(t.w_BN_B);
        EXPECT_NEAR(s.tach.h_Nms[i] - js * s.tach.speed_rad_s[i], ajw, 1e-12 * std::fabs(t.h_Nms[i]) + 1e-20);
      }
      sim.apply_command(cmd);
      sim.advance();
    }
  }
  sc.tachometer.noise_rad_s = 0.5;
  sc.tachometer.quantum_rad_s = 0.1;
  Simulation sim(sc);
  while (!sim.done()) {
    const SensorFrame& s = sim.sensors();
    const TruthState t = sim.truth();
    for (std::size_t i = 0; i < 3; ++i) {
      const double js = sc.plant.wheels[i].spin_inertia;
      const double err = s.tach.speed_rad_s[i] - t.speed_rad_s[i];
      EXPECT_NEAR(s.tach.h_Nms[i], t.h_Nms[i] + js * err, 1e-15);
      EXPECT_NEAR(std::remainder(s.tach.speed_rad_s[i], 0.1), 0.0, 1e-12);
    }
    sim.advance();
  }
}
