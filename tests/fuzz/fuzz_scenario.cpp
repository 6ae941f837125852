// libFuzzer target scenario: the sim's scenario loader (sim/src/scenario.cpp, scenario_toml.cpp, fsw_table.cpp,
// toml++) on arbitrary text (docs/fuzzing.md).
//
// Input: the text of a scenario file (parse_scenario, the loader's text entry point; relative paths resolve
// against a directory that does not exist, so nothing is read from disk).
// Invariants: the loader returns a Scenario or throws ScenarioError with a message naming the file; any other
// exception, a crash or undefined behaviour is a finding. A returned Scenario is one the sim can run: positive
// finite periods with sim_dt_s dividing fsw_period_s, 0..4 wheels with unit axes, a unit initial attitude, and
// an FSW table whose image passes the flight core's range check (adcs_table_image_check); its echo
// (echo_json) and its table's TOML are produced without an exception.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "sim/scenario.hpp"
#include "sim/scenario_echo.hpp"

namespace {

constexpr const char* kFile = "/nonexistent/fuzz/scenario.toml";

[[noreturn]] void violated(const char* what, const std::string& detail) {
  std::fprintf(stderr, "\nFUZZ INVARIANT VIOLATED: %s\n  %s\n", what, detail.c_str());
  std::abort();
}

void check(bool ok, const char* what, const std::string& detail = "") {
  if (!ok) {
    violated(what, detail);
  }
}

void check_scenario(const adcs::sim::Scenario& sc) {
  check(std::isfinite(sc.fsw_period_s) && sc.fsw_period_s > 0.0, "fsw_period_s", std::to_string(sc.fsw_period_s));
  check(std::isfinite(sc.sim_dt_s) && sc.sim_dt_s > 0.0 && sc.sim_dt_s <= sc.fsw_period_s, "sim_dt_s",
        std::to_string(sc.sim_dt_s));
  check(sc.substeps() >= 1, "substeps", std::to_string(sc.substeps()));
  check(std::isfinite(sc.duration_s) && sc.duration_s > 0.0, "duration_s", std::to_string(sc.duration_s));
  check(sc.plant.n_wheels >= 0 && sc.plant.n_wheels <= 4, "n_wheels", std::to_string(sc.plant.n_wheels));
  for (int j = 0; j < sc.plant.n_wheels; ++j) {
    check(std::fabs(sc.plant.wheels[static_cast<std::size_t>(j)].axis_B.norm() - 1.0) < 1e-9, "wheel axis not unit");
  }
  check(std::fabs(sc.q0_BN.norm() - 1.0) < 1e-9, "initial attitude not unit");
  if (sc.fsw_table) {
    adcs_table_diag_t d{};
    check(adcs_table_image_check(&sc.fsw_table->image(), &d) == ADCS_OK, "resolved FSW table fails its range check",
          "field " + std::to_string(d.field) + " element " + std::to_string(d.element) + " rule " +
              std::to_string(d.rule));
    (void)sc.fsw_table->toml(0);
  }
  (void)adcs::sim::echo_json(sc);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 65536U) {
    return 0;
  }
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const adcs::sim::Scenario sc = adcs::sim::parse_scenario(text, kFile);
    check_scenario(sc);
  } catch (const adcs::sim::ScenarioError& e) {
    const std::string msg = e.what();
    check(msg.rfind(kFile, 0) == 0, "ScenarioError message does not start with the file", msg);
  } catch (const std::exception& e) {
    violated("exception other than ScenarioError", e.what());
  } catch (...) {
    violated("non-standard exception", "");
  }
  return 0;
}
