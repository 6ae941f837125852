// adcs_bench_sim [SCENARIO] [--min-steps-per-s X]
// Plant throughput: RK4 steps per second for the scenario (default: UYS-1, 3 wheels, all environment models
// on, 300 s at 1 ms = 300,000 RK4 steps), through the full Simulation loop (sensors every FSW step, command,
// advance). Exit 1 if --min-steps-per-s is given and not met.
#include "sim/scenario.hpp"
#include "sim/simulation.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

int main(int argc, char** argv) {
  std::string path = "scenarios/uys1_bench_env.toml";
  double min_rate = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--min-steps-per-s" && i + 1 < argc) {
      min_rate = std::atof(argv[++i]);
    } else {
      path = a;
    }
  }
  try {
    const adcs::sim::Scenario sc = adcs::sim::load_scenario(path);
    const auto& e = sc.plant.environment;
    adcs::sim::Simulation sim(sc);
    adcs::sim::WheelCommand cmd;
    cmd.torque_Nm = {{1e-4, -1e-4, 5e-5, 0.0}};
    const auto t0 = std::chrono::steady_clock::now();
    double checksum = 0.0;
    while (!sim.done()) {
      checksum += sim.sensors().star.q_BN(3);
      sim.apply_command(cmd);
      sim.advance();
    }
    const auto t1 = std::chrono::steady_clock::now();
    const double wall = std::chrono::duration<double>(t1 - t0).count();
    const double steps = static_cast<double>(sim.total_steps()) * sc.substeps();
    const double rate = steps / wall;
    std::printf("adcs_bench_sim: %s\n", path.c_str());
    std::printf("  models: gravity_gradient=%d srp=%d magnetic=%d drag=%d profiles=%zu wheels=%d\n",
                e.gravity_gradient ? 1 : 0, e.srp.enabled ? 1 : 0, e.magnetic.enabled ? 1 : 0,
                e.drag.enabled ? 1 : 0, e.profiles.size(), sc.plant.n_wheels);
    std::printf("  %.0f RK4 steps (dt %.4g s, %.1f s simulated) in %.4f s wall: %.3g steps/s (checksum %.6f)\n",
                steps, sc.sim_dt_s, sc.duration_s, wall, rate, checksum);
    if (min_rate > 0.0 && rate < min_rate) {
      std::printf("  FAIL: below --min-steps-per-s %.3g\n", min_rate);
      return 1;
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "adcs_bench_sim: %s\n", ex.what());
    return 2;
  }
  return 0;
}
