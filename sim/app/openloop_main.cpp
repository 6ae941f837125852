// adcs_sim_openloop SCENARIO [--torque-csv FILE] --out truth.csv [--every N]
// Drives the wheels from a torque table instead of the FSW and writes the truth trajectory.
// Exit codes: 0 success, 2 usage error, 3 scenario error, 4 torque table error, 5 output error, 1 other.
#include "sim/io.hpp"
#include "sim/scenario.hpp"
#include "sim/simulation.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

namespace {

constexpr int kExitOk = 0;
constexpr int kExitOther = 1;
constexpr int kExitUsage = 2;
constexpr int kExitScenario = 3;
constexpr int kExitTorque = 4;
constexpr int kExitOutput = 5;

void usage() {
  std::fprintf(stderr,
               "usage: adcs_sim_openloop SCENARIO [--torque-csv FILE] --out TRUTH.csv [--every N]\n"
               "  --torque-csv  time,tau_0..tau_{n-1} [s, N m] (default: [openloop] torque_csv of the scenario)\n"
               "  --out         truth CSV: t,q1..q4,wx,wy,wz,h_0..h_{n-1} at FSW steps\n"
               "  --every N     write every N-th FSW step (default 1)\n"
               "exit codes: 0 ok, 2 usage, 3 scenario error, 4 torque table error, 5 output error\n");
}

void write_row(std::FILE* f, const adcs::sim::TruthState& ts) {
  std::fprintf(f, "%.9f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", ts.t, ts.q_BN(0), ts.q_BN(1), ts.q_BN(2),
               ts.q_BN(3), ts.w_BN_B(0), ts.w_BN_B(1), ts.w_BN_B(2));
  for (int i = 0; i < ts.n_wheels; ++i) {
    std::fprintf(f, ",%.17g", ts.h_Nms[static_cast<std::size_t>(i)]);
  }
  std::fputc('\n', f);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_path;
  std::string torque_path;
  std::string out_path;
  long every = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--torque-csv" || a == "--out" || a == "--every") && i + 1 < argc) {
      const std::string v = argv[++i];
      if (a == "--torque-csv") {
        torque_path = v;
      } else if (a == "--out") {
        out_path = v;
      } else {
        char* end = nullptr;
        every = std::strtol(v.c_str(), &end, 10);
        if (*end != '\0' || every < 1) {
          std::fprintf(stderr, "adcs_sim_openloop: --every needs a positive integer\n");
          return kExitUsage;
        }
      }
    } else if (a == "-h" || a == "--help") {
      usage();
      return kExitOk;
    } else if (!a.empty() && a[0] != '-' && scenario_path.empty()) {
      scenario_path = a;
    } else {
      std::fprintf(stderr, "adcs_sim_openloop: unexpected argument '%s'\n", a.c_str());
      usage();
      return kExitUsage;
    }
  }
  if (scenario_path.empty() || out_path.empty()) {
    usage();
    return kExitUsage;
  }
  try {
    adcs::sim::Scenario sc;
    try {
      sc = adcs::sim::load_scenario(scenario_path);
    } catch (const adcs::sim::ScenarioError& e) {
      std::fprintf(stderr, "adcs_sim_openloop: %s\n", e.what());
      return kExitScenario;
    }
    if (torque_path.empty()) {
      torque_path = sc.torque_csv;
    }
    if (torque_path.empty()) {
      std::fprintf(stderr, "adcs_sim_openloop: no torque table (--torque-csv or [openloop] torque_csv)\n");
      return kExitUsage;
    }
    adcs::sim::TorqueTable table;
    try {
      table = adcs::sim::TorqueTable::load(torque_path, sc.plant.n_wheels);
    } catch (const adcs::sim::CsvError& e) {
      std::fprintf(stderr, "adcs_sim_openloop: %s\n", e.what());
      return kExitTorque;
    }
    std::FILE* f = std::fopen(out_path.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "adcs_sim_openloop: cannot write '%s'\n", out_path.c_str());
      return kExitOutput;
    }
    std::fprintf(f, "t_s,q1,q2,q3,q4,wx_rad_s,wy_rad_s,wz_rad_s");
    for (int i = 0; i < sc.plant.n_wheels; ++i) {
      std::fprintf(f, ",h%d_Nms", i);
    }
    std::fputc('\n', f);
    adcs::sim::Simulation sim(sc);
    adcs::sim::WheelCommand cmd;
    while (!sim.done()) {
      if (sim.step() % every == 0) {
        write_row(f, sim.truth());
      }
      cmd.torque_Nm = table.at(sim.time());
      sim.apply_command(cmd);
      sim.advance();
    }
    write_row(f, sim.truth());
    const bool ok = (std::fflush(f) == 0) && (std::ferror(f) == 0);
    if (std::fclose(f) != 0 || !ok) {
      std::fprintf(stderr, "adcs_sim_openloop: error writing '%s'\n", out_path.c_str());
      return kExitOutput;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "adcs_sim_openloop: %s\n", e.what());
    return kExitOther;
  }
  return kExitOk;
}
