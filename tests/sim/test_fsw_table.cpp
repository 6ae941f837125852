// Resolution of scenarios into the FSW parameter table (sim/fsw_table.hpp, docs/sim.md "The FSW table"):
// the shipped scenarios give the UYS-1 default image except for what they set; the FSW's model of the
// spacecraft comes from [spacecraft] / [[actuators.wheel]] or [fsw.model]; every conversion of the registry;
// every refusal names the file, the key, the value and the bound; the TOML the sim node prints.
#include "sim/fsw_table.hpp"
#include "sim/scenario.hpp"

#include "adcs_table_meta.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

using namespace adcs::sim;

namespace {

const std::string kScen = ADCS_SCENARIO_DIR;
const std::string kFile = "cases/fsw_case.toml";  // the file name every message must carry
constexpr double kD2R = ADCS_DEG2RAD;

std::string read(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// uys1_pd_mekf_2hz.toml without its [fsw] table (UYS-1, 3 wheels on x, y, z, 10 ms FSW period).
std::string base() {
  const std::string s = read(kScen + "/uys1_pd_mekf_2hz.toml");
  return s.substr(0, s.find("[fsw]"));
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) {
    s.replace(p, from.size(), to);
  }
  return s;
}

FswTable table_of(const std::string& text) {
  const Scenario sc = parse_scenario(text, kFile);
  EXPECT_TRUE(sc.fsw_table.has_value());
  return sc.fsw_table.value_or(FswTable());
}

FswTable with_fsw(const std::string& fsw) { return table_of(base() + fsw); }

int F(const char* name) { return fsw_field(name); }

std::uint64_t bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// The scenario is refused with this kind and key, and the message holds the file, the key and fragments.
void expect_refused(const std::string& text, ScenarioError::Kind kind, const std::string& key,
                    const std::vector<std::string>& fragments = {}) {
  try {
    (void)parse_scenario(text, kFile);
    ADD_FAILURE() << "accepted; expected " << to_string(kind) << " '" << key << "'";
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.kind(), kind) << msg;
    EXPECT_EQ(e.key(), key) << msg;
    EXPECT_EQ(e.file(), kFile) << msg;
    EXPECT_NE(msg.find(kFile), std::string::npos) << msg;
    EXPECT_NE(msg.find("'" + key + "'"), std::string::npos) << msg;
    for (const std::string& f : fragments) {
      EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
    }
  }
}

const std::string kThreeAxes = "[[actuators.wheel]]\naxis_B = [0.0, 0.0, 1.0]";

}  // namespace

// ---- shipped scenarios -------------------------------------------------------------------------------------

// Every shipped UYS-1 scenario resolves to the default image, bit for bit, except for the elements of the
// fields its [fsw] keys set (expected values below); the FSW's model equals the default UYS-1 model.
TEST(FswTableShipped, DefaultImageExceptTheKeysSet) {
  RecordProperty("req", "SIM-TBL-01");
  using Overrides = std::map<std::string, std::vector<std::pair<int, double>>>;  // field -> (element, value)
  const double arw = 0.15 * (kD2R / 60.0);
  const double rrw = 0.5 * (kD2R / 3600.0 / 60.0);
  const double bias = 30.0 * (kD2R / 3600.0);
  const std::map<std::string, Overrides> expected = {
      {"uys1_pd_ekf", {}},
      {"uys1_pd_ekf_2hz", {}},
      {"uys1_bench_env", {}},
      {"uys1_perturbed", {}},  // faults.true_inertia_kg_m2 is the plant's truth, not the FSW's model
      {"uys1_perturbed_as_published", {}},
      {"uys1_pd_mekf_2hz", {{"estimator", {{0, 3}}}}},
      {"uys1_pd_mekf_gyro_2hz",
       {{"estimator", {{0, 3}}},
        {"gyro", {{0, 1}}},
        {"mekf_gyro_arw_sq", {{0, arw * arw}}},
        {"mekf_gyro_rrw_sq", {{0, rrw * rrw}}},
        {"mekf_gyro_bias0_var", {{0, bias * bias}}}}},
      {"uys1_rate_damping",
       {{"rd_enter_rad_s", {{0, 8.0 * kD2R}}}, {"rd_exit_rad_s", {{0, 1.0 * kD2R}}}, {"rd_dwell_us", {{0, 5e6}}}}},
      {"uys1_robust_pd", {{"controller", {{0, 2}}}}},
      {"uys1_perturbed_robust_pd", {{"controller", {{0, 2}}}}},
      {"uys1_robust_pid", {{"controller", {{0, 3}}}}},
      {"uys1_st_outage", {{"st_fallback_us", {{0, 30e6}}}}},
      {"uys1_ua_horri_palmer", {{"controller", {{0, 4}}}, {"ua_law", {{0, 0}}}, {"wheel_enabled", {{2, 0}}}}},
      {"uys1_ua_proposed", {{"controller", {{0, 4}}}, {"ua_law", {{0, 1}}}, {"wheel_enabled", {{2, 0}}}}},
      {"uys1_ua_hybrid", {{"controller", {{0, 4}}}, {"ua_law", {{0, 2}}}, {"wheel_enabled", {{2, 0}}}}},
      {"uys1_wheel_fail_fdir", {{"controller", {{0, 2}}}, {"ua_law", {{0, 2}}}}},
  };
  const FswTable def;
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kScen)) {
    const std::string name = entry.path().stem().string();
    if (entry.path().extension() != ".toml" || name == "cbers4_open_loop" || name == "pyramid4_pd_mekf_2hz" ||
        name == "uys1_permuted_x1p5_pd_mekf_2hz") {
      continue;  // open loop, or another spacecraft model (tests below)
    }
    ASSERT_EQ(expected.count(name), 1U) << name << ": shipped scenario without an expectation here";
    const Scenario sc = load_scenario(entry.path().string());
    ASSERT_TRUE(sc.fsw_table.has_value()) << name;
    const FswTable& t = *sc.fsw_table;
    const Overrides& ov = expected.at(name);
    for (int f = 0; f < static_cast<int>(ADCS_TABLE_N_FIELDS); ++f) {
      for (int e = 0; e < static_cast<int>(adcs_table_field_info[f].count); ++e) {
        double want = def.get(f, e);
        const auto it = ov.find(adcs_table_meta[f].name);
        if (it != ov.end()) {
          for (const auto& [el, v] : it->second) {
            want = (el == e) ? v : want;
          }
        }
        EXPECT_EQ(bits(t.get(f, e)), bits(want)) << name << ": " << adcs_table_meta[f].name << "[" << e << "] = "
                                                 << t.get(f, e) << ", expected " << want;
      }
    }
    if (ov.empty()) {
      EXPECT_EQ(t.crc(), def.crc()) << name;
    }
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(expected.size()));
}

TEST(FswTableShipped, Uys1PdMekf2HzProvenance) {
  RecordProperty("req", "SIM-TBL-01");
  const Scenario sc = load_scenario(kScen + "/uys1_pd_mekf_2hz.toml");
  const FswTable& t = *sc.fsw_table;
  EXPECT_EQ(t.get(F("estimator")), 3.0);  // mekf
  EXPECT_EQ(t.origin(F("estimator")).key, "fsw.estimator");
  EXPECT_EQ(t.origin(F("kd")).key, "fsw.kd");
  EXPECT_EQ(t.origin(F("dt_s")).key, "simulation.fsw_period_s");
  EXPECT_EQ(t.origin(F("J_B"), 4).key, "spacecraft.inertia_kg_m2");
  EXPECT_EQ(t.origin(F("wheel_axis_B"), 4).key, "actuators.wheel[1].axis_B");
  EXPECT_EQ(t.origin(F("wheel_torque_max_Nm"), 2).key, "actuators.wheel[2].torque_max_Nm");
  EXPECT_EQ(t.origin(F("wheel_torque_max_Nm"), 3).key, "");  // unused slot: the default image's
  EXPECT_TRUE(t.is_default(F("ekf_Q_diag")));
  EXPECT_FALSE(t.is_default(F("kp")));  // set by the file (to the default's value)
  const std::vector<std::string> keys = t.keys();
  for (const char* k : {"simulation.fsw_period_s", "spacecraft.inertia_kg_m2", "actuators.wheel", "fsw.estimator",
                        "fsw.controller", "fsw.kp", "fsw.kd", "actuators.wheel[0].momentum_max_Nms"}) {
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << k;
  }
  EXPECT_EQ(std::find(keys.begin(), keys.end(), "fsw.q_ref"), keys.end());
}

TEST(FswTableShipped, OpenLoopScenarioHasNoTable) {
  RecordProperty("req", "SIM-TBL-01");
  const Scenario c = load_scenario(kScen + "/cbers4_open_loop.toml");
  EXPECT_FALSE(c.fsw_table.has_value());
  // With an [fsw] table the FSW's model is resolved: CBERS-4's 1000 N m wheels are beyond the table's bound.
  expect_refused(read(kScen + "/cbers4_open_loop.toml") + "\n[fsw]\nestimator = \"ekf\"\n",
                 ScenarioError::Kind::out_of_range, "actuators.wheel[0].torque_max_Nm", {"1000", "10] N m"});
}

// ---- the FSW's model from the plant description ------------------------------------------------------------

TEST(FswTableModel, PyramidOfFourWithProductsOfInertia) {
  RecordProperty("req", "SIM-TBL-01");
  const Scenario sc = load_scenario(kScen + "/pyramid4_pd_mekf_2hz.toml");
  ASSERT_TRUE(sc.fsw_table.has_value());
  const FswTable& t = *sc.fsw_table;
  const double J[9] = {0.30, 0.004, -0.002, 0.004, 0.25, 0.003, -0.002, 0.003, 0.12};
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(t.get(F("J_B"), i), J[i]) << i;
  }
  EXPECT_EQ(t.get(F("n_wheels")), 4.0);
  const double s = std::sqrt(2.0 / 3.0);
  const double c = std::sqrt(1.0 / 3.0);
  const double axes[4][3] = {{s, 0, c}, {-s, 0, c}, {0, s, c}, {0, -s, c}};
  for (int j = 0; j < 4; ++j) {
    for (int k = 0; k < 3; ++k) {
      // as the plant normalised it, bit for bit
      EXPECT_EQ(t.get(F("wheel_axis_B"), 3 * j + k), sc.plant.wheels[static_cast<std::size_t>(j)].axis_B(k));
      EXPECT_NEAR(t.get(F("wheel_axis_B"), 3 * j + k), axes[j][k], 1e-15);
    }
    EXPECT_EQ(t.get(F("wheel_torque_max_Nm"), j), 2.0e-3);
    EXPECT_EQ(t.get(F("wheel_h_max_Nms"), j), 30.0e-3);
    EXPECT_EQ(t.get(F("wheel_enabled"), j), 1.0);
  }
  EXPECT_EQ(t.get(F("wheel_limit")), 1.0);  // scale
  EXPECT_EQ(t.get(F("estimator")), 3.0);
  EXPECT_EQ(t.get(F("controller")), 1.0);
  EXPECT_EQ(t.origin(F("wheel_axis_B"), 11).key, "actuators.wheel[3].axis_B");
}

TEST(FswTableModel, PermutedWheelsAndScaledInertia) {
  RecordProperty("req", "SIM-TBL-01");
  const Scenario sc = load_scenario(kScen + "/uys1_permuted_x1p5_pd_mekf_2hz.toml");
  ASSERT_TRUE(sc.fsw_table.has_value());
  const FswTable& t = *sc.fsw_table;
  const double diag[3] = {1.5 * 0.1521, 1.5 * 0.1521, 1.5 * 0.0375};
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(t.get(F("J_B"), 3 * i + k), sc.inertia_nominal(i, k));
      EXPECT_DOUBLE_EQ(t.get(F("J_B"), 3 * i + k), (i == k) ? diag[i] : 0.0);
    }
  }
  const double axes[4][3] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}};  // z, x, y; slot 3 unused
  for (int j = 0; j < 4; ++j) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(t.get(F("wheel_axis_B"), 3 * j + k), axes[j][k]) << j << " " << k;
    }
    EXPECT_EQ(t.get(F("wheel_enabled"), j), j < 3 ? 1.0 : 0.0);
  }
  EXPECT_EQ(t.get(F("n_wheels")), 3.0);
  EXPECT_EQ(t.get(F("estimator")), 3.0);
  // The inertia x 1.5 case written by hand on the UYS-1 base gives the same model.
  const FswTable h = table_of(
      replace(base(), "inertia_kg_m2 = [0.1521, 0.1521, 0.0375]", "inertia_kg_m2 = [0.22815, 0.22815, 0.05625]"));
  EXPECT_EQ(h.get(F("J_B"), 0), t.get(F("J_B"), 0));
  EXPECT_EQ(h.get(F("J_B"), 8), t.get(F("J_B"), 8));
}

TEST(FswTableModel, UnnormalisedAxesAndLimitsFromTheActuators) {
  RecordProperty("req", "SIM-TBL-01");
  std::string s = replace(base(), "axis_B = [0.0, 1.0, 0.0]", "axis_B = [0.0, 3.0, 4.0]");
  s = replace(s, "axis_B = [0.0, 0.0, 1.0]\nspin_inertia_kg_m2 = 4.77e-5\ntorque_max_Nm = 2.0e-3",
              "axis_B = [0.0, 0.0, 1.0]\nspin_inertia_kg_m2 = 4.77e-5\ntorque_max_Nm = 5.0e-3");
  const Scenario sc = parse_scenario(s, kFile);
  const FswTable& t = *sc.fsw_table;
  EXPECT_EQ(t.get(F("wheel_axis_B"), 4), 0.6);
  EXPECT_EQ(t.get(F("wheel_axis_B"), 5), 0.8);
  EXPECT_EQ(t.get(F("wheel_axis_B"), 5), sc.plant.wheels[1].axis_B(2));
  EXPECT_EQ(t.get(F("wheel_torque_max_Nm"), 2), 5.0e-3);
}

TEST(FswTableModel, FullInertiaMatrixWithProductsOfInertia) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable t = table_of(replace(base(), "inertia_kg_m2 = [0.1521, 0.1521, 0.0375]",
                                      "inertia_kg_m2 = [[0.1521, -0.002, 0.001], [-0.002, 0.1521, 0.0005], "
                                      "[0.001, 0.0005, 0.0375]]"));
  EXPECT_EQ(t.get(F("J_B"), 1), -0.002);
  EXPECT_EQ(t.get(F("J_B"), 3), -0.002);
  EXPECT_EQ(t.get(F("J_B"), 2), 0.001);
  EXPECT_EQ(t.get(F("J_B"), 7), 0.0005);
}

// ---- [fsw.model] ----------------------------------------------------------------------------------------

TEST(FswTableModel, FswModelInertiaOnly) {
  RecordProperty("req", "SIM-TBL-01");
  const Scenario sc = parse_scenario(base() + "[fsw.model]\ninertia_kg_m2 = [[0.2, 0.01, 0.0], [0.01, 0.18, 0.0], "
                                              "[0.0, 0.0, 0.05]]\n",
                                     kFile);
  const FswTable& t = *sc.fsw_table;
  EXPECT_EQ(t.get(F("J_B"), 0), 0.2);
  EXPECT_EQ(t.get(F("J_B"), 1), 0.01);
  EXPECT_EQ(t.get(F("J_B"), 4), 0.18);
  EXPECT_EQ(t.origin(F("J_B"), 1).key, "fsw.model.inertia_kg_m2");
  EXPECT_EQ(sc.plant.inertia(0, 0), 0.1521);  // the plant keeps its own
  EXPECT_EQ(sc.inertia_nominal(0, 1), 0.0);
  EXPECT_EQ(t.get(F("n_wheels")), 3.0);  // wheels from the actuators
  EXPECT_EQ(t.origin(F("wheel_axis_B"), 0).key, "actuators.wheel[0].axis_B");
  // 3 numbers: a diagonal.
  const FswTable d = with_fsw("[fsw.model]\ninertia_kg_m2 = [0.3, 0.3, 0.1]\n");
  EXPECT_EQ(d.get(F("J_B"), 8), 0.1);
  EXPECT_EQ(d.get(F("J_B"), 1), 0.0);
}

TEST(FswTableModel, FswModelWheelsReplaceTheList) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable t = with_fsw(
      "[fsw.model]\n"
      "[[fsw.model.wheel]]\naxis_B = [0.0, 1.0, 0.0]\ntorque_max_Nm = 1.0e-3\nmomentum_max_Nms = 20.0e-3\n"
      "[[fsw.model.wheel]]\naxis_B = [2.0, 0.0, 0.0]\n"
      "[[fsw.model.wheel]]\naxis_B = [0.0, 0.0, 1.0]\ntorque_max_Nm = 3.0e-3\n"
      "[[fsw.model.wheel]]\naxis_B = [1.0, 1.0, 1.0]\ntorque_max_Nm = 4.0e-3\nmomentum_max_Nms = 10.0e-3\n");
  EXPECT_EQ(t.get(F("n_wheels")), 4.0);
  EXPECT_EQ(t.origin(F("n_wheels")).key, "fsw.model.wheel");
  EXPECT_EQ(t.get(F("wheel_axis_B"), 1), 1.0);
  EXPECT_EQ(t.get(F("wheel_axis_B"), 3), 1.0);  // normalised
  EXPECT_DOUBLE_EQ(t.get(F("wheel_axis_B"), 9), 1.0 / std::sqrt(3.0));
  EXPECT_EQ(t.get(F("wheel_torque_max_Nm"), 0), 1.0e-3);
  EXPECT_EQ(t.get(F("wheel_h_max_Nms"), 0), 20.0e-3);
  // partial entries: the same-index actuator's values
  EXPECT_EQ(t.get(F("wheel_torque_max_Nm"), 1), 2.0e-3);
  EXPECT_EQ(t.origin(F("wheel_torque_max_Nm"), 1).key, "actuators.wheel[1].torque_max_Nm");
  EXPECT_EQ(t.get(F("wheel_torque_max_Nm"), 2), 3.0e-3);
  EXPECT_EQ(t.origin(F("wheel_torque_max_Nm"), 2).key, "fsw.model.wheel[2].torque_max_Nm");
  EXPECT_EQ(t.get(F("wheel_h_max_Nms"), 2), 30.0e-3);
  EXPECT_EQ(t.origin(F("wheel_h_max_Nms"), 2).key, "actuators.wheel[2].momentum_max_Nms");
  EXPECT_EQ(t.get(F("wheel_torque_max_Nm"), 3), 4.0e-3);  // beyond the actuators: given
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(t.get(F("wheel_enabled"), j), 1.0);
  }
}

TEST(FswTableModel, FswModelFewerWheels) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable t = with_fsw(
      "[fsw]\ncontroller = \"underactuated\"\n[fsw.model]\n"
      "[[fsw.model.wheel]]\naxis_B = [1.0, 0.0, 0.0]\n[[fsw.model.wheel]]\naxis_B = [0.0, 1.0, 0.0]\n");
  EXPECT_EQ(t.get(F("n_wheels")), 2.0);
  for (int j = 2; j < 4; ++j) {
    EXPECT_EQ(t.get(F("wheel_enabled"), j), 0.0);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(t.get(F("wheel_axis_B"), 3 * j + k), 0.0);
    }
    EXPECT_EQ(t.get(F("wheel_torque_max_Nm"), j), 2.0e-3);  // the default image's limits
    EXPECT_EQ(t.origin(F("wheel_torque_max_Nm"), j).key, "");
  }
}

TEST(FswTableModel, FswModelRefusals) {
  RecordProperty("req", "SIM-TBL-01");
  using K = ScenarioError::Kind;
  expect_refused(base() + "[fsw.model]\ninertia = [1.0, 1.0, 1.0]\n", K::unknown_key, "fsw.model.inertia");
  expect_refused(base() + "[fsw.model]\n[[fsw.model.wheel]]\naxis_B = [1.0, 0.0, 0.0]\nspin = 1.0\n",
                 K::unknown_key, "fsw.model.wheel[0].spin");
  expect_refused(base() + "[fsw.model]\n[[fsw.model.wheel]]\ntorque_max_Nm = 1.0e-3\n", K::missing_key,
                 "fsw.model.wheel[0].axis_B");
  expect_refused(base() + "[fsw.model]\ninertia_kg_m2 = [[0.2, 0.01, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.1]]\n",
                 K::invalid, "fsw.model.inertia_kg_m2", {"not symmetric", "0.01"});
  expect_refused(base() + "[fsw.model]\ninertia_kg_m2 = [0.2, -0.1, 0.1]\n", K::invalid, "fsw.model.inertia_kg_m2",
                 {"not positive definite", "-0.1", "> 0"});
  expect_refused(base() + "[fsw.model]\ninertia_kg_m2 = [0.1, 0.1, 0.3]\n", K::invalid, "fsw.model.inertia_kg_m2",
                 {"triangle inequality"});
  expect_refused(base() + "[fsw.model]\n[[fsw.model.wheel]]\naxis_B = [0.0, 0.0, 0.0]\n", K::out_of_range,
                 "fsw.model.wheel[0].axis_B", {"non-zero"});
  std::string five = "[fsw.model]\n";
  for (int i = 0; i < 5; ++i) {
    five += "[[fsw.model.wheel]]\naxis_B = [1.0, " + std::to_string(i) + ".0, 0.5]\n";
  }
  expect_refused(base() + five, K::out_of_range, "fsw.model.wheel", {"at most 4"});
  // beyond the actuators a limit has nothing to default from
  expect_refused(base() + "[fsw.model]\n"
                     "[[fsw.model.wheel]]\naxis_B = [1.0, 0.0, 0.0]\n[[fsw.model.wheel]]\naxis_B = [0.0, 1.0, 0.0]\n"
                     "[[fsw.model.wheel]]\naxis_B = [0.0, 0.0, 1.0]\n[[fsw.model.wheel]]\naxis_B = [1.0, 1.0, 1.0]\n"
                     "torque_max_Nm = 1.0e-3\n",
                 K::missing_key, "fsw.model.wheel[3].momentum_max_Nms");
  expect_refused(base() + "[fsw.model]\n[[fsw.model.wheel]]\naxis_B = [1.0, 0.0, 0.0]\ntorque_max_Nm = \"big\"\n",
                 K::wrong_type, "fsw.model.wheel[0].torque_max_Nm");
}

// ---- conversions -------------------------------------------------------------------------------------------

TEST(FswTableTransform, ScaleDegreesAndSeconds) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable t = with_fsw(
      "[fsw]\nw_meas_max_deg_s = 20.0\nrd_enter_deg_s = 8\nw_ref_deg_s = [0.1, -0.2, 0.3]\n"
      "st_outage_s = 2.5\nrd_dwell_s = 1.0000004\nmode_min_dwell_s = 1.0000006\nst_fallback_s = 0.1234567\n");
  EXPECT_EQ(t.get(F("w_meas_max_rad_s")), 20.0 * ADCS_DEG2RAD);
  EXPECT_EQ(t.get(F("rd_enter_rad_s")), 8.0 * ADCS_DEG2RAD);
  EXPECT_EQ(t.get(F("w_ref_rad_s"), 1), -0.2 * ADCS_DEG2RAD);
  EXPECT_EQ(t.get(F("st_outage_us")), 2500000.0);
  EXPECT_EQ(t.get(F("rd_dwell_us")), 1000000.0);        // nearest us
  EXPECT_EQ(t.get(F("mode_min_dwell_us")), 1000001.0);  // nearest us
  EXPECT_EQ(t.get(F("st_fallback_us")), 123457.0);
  EXPECT_EQ(t.image().st_outage_us[0], 2500000);
  EXPECT_EQ(t.origin(F("w_ref_rad_s"), 2).value, 0.3);  // the value as written, in deg/s
}

TEST(FswTableTransform, SquareOfOneSigma) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable t = with_fsw(
      "[fsw]\nmekf_att_noise_deg = [0.01, 0.02, 0.03]\nmekf_torque_noise_Nm = 1.0e-5\n"
      "mekf_gyro_bias_sigma_deg_h = 10.0\n");
  const double a[3] = {0.01 * ADCS_DEG2RAD, 0.02 * ADCS_DEG2RAD, 0.03 * ADCS_DEG2RAD};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(t.get(F("mekf_R_att"), i), a[i] * a[i]);
  }
  EXPECT_EQ(t.get(F("mekf_torque_noise_sq")), 1.0e-5 * 1.0e-5);
  const double b = 10.0 * (ADCS_DEG2RAD / 3600.0);
  EXPECT_EQ(t.get(F("mekf_gyro_bias0_var")), b * b);
}

TEST(FswTableTransform, StepsIndependentOfKeyOrder) {
  RecordProperty("req", "SIM-TBL-01");
  const std::string keys_a = "[fsw]\nfdir_persist_s = 0.5\nkd = 3.0\nfdir_filter_s = 0.2\n";
  const std::string keys_b = "[fsw]\nfdir_filter_s = 0.2\nkd = 3.0\nfdir_persist_s = 0.5\n";
  const FswTable a = with_fsw(keys_a);
  const FswTable b = with_fsw(keys_b);
  EXPECT_EQ(a.get(F("fdir_persist_steps")), 50.0);  // 0.5 s / 10 ms
  EXPECT_EQ(a.crc(), b.crc());
  // A 20 ms FSW period, with [simulation] written after [fsw]: 25 steps.
  std::string s = replace(base(), "fsw_period_s = 0.01", "fsw_period_s = 0.02");
  const std::size_t sim = s.find("[simulation]");
  const std::size_t end = s.find("[spacecraft]");
  const std::string sim_table = s.substr(sim, end - sim);
  s.erase(sim, end - sim);
  const FswTable c = table_of(s + keys_b + "\n" + sim_table);
  EXPECT_EQ(c.get(F("fdir_persist_steps")), 25.0);
  EXPECT_EQ(c.get(F("dt_s")), 0.02);
  const FswTable r = with_fsw("[fsw]\nfdir_persist_s = 0.014\n");  // 1.4 steps -> 1
  EXPECT_EQ(r.get(F("fdir_persist_steps")), 1.0);
}

TEST(FswTableTransform, Sym2BothForms) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable two = with_fsw("[fsw]\nrobust_pd_Kp1 = [2.0e6, -0.1e6]\n");
  const FswTable nine = with_fsw(
      "[fsw]\nrobust_pd_Kp1 = [2.0e6, -0.1e6, -0.1e6, -0.1e6, 2.0e6, -0.1e6, -0.1e6, -0.1e6, 2.0e6]\n");
  const FswTable rows = with_fsw(
      "[fsw]\nrobust_pd_Kp1 = [[2.0e6, -0.1e6, -0.1e6], [-0.1e6, 2.0e6, -0.1e6], [-0.1e6, -0.1e6, 2.0e6]]\n");
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(two.get(F("robust_pd_Kp1"), i), (i % 4 == 0) ? 2.0e6 : -0.1e6) << i;
    EXPECT_EQ(nine.get(F("robust_pd_Kp1"), i), two.get(F("robust_pd_Kp1"), i)) << i;
    EXPECT_EQ(rows.get(F("robust_pd_Kp1"), i), two.get(F("robust_pd_Kp1"), i)) << i;
  }
  EXPECT_EQ(two.crc(), rows.crc());
  // A general symmetric matrix in the 3x3 form.
  const FswTable g = with_fsw("[fsw]\nrobust_pid_Kd1 = [[3.0, 1.0, 0.5], [1.0, 4.0, 0.25], [0.5, 0.25, 5.0]]\n");
  EXPECT_EQ(g.get(F("robust_pid_Kd1"), 5), 0.25);
  EXPECT_EQ(g.get(F("robust_pid_Kd1"), 7), 0.25);
  using K = ScenarioError::Kind;
  expect_refused(base() + "[fsw]\nrobust_pd_Kd1 = [[3.0, 1.0, 0.5], [1.5, 4.0, 0.25], [0.5, 0.25, 5.0]]\n",
                 K::invalid, "fsw.robust_pd_Kd1", {"not symmetric"});
  expect_refused(base() + "[fsw]\nrobust_pd_Kd1 = [1.0, 2.0, 3.0]\n", K::wrong_type, "fsw.robust_pd_Kd1",
                 {"[diagonal, off-diagonal]"});
}

TEST(FswTableTransform, Broadcast) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable one = with_fsw("[fsw]\nua_K = 3.0\n");
  EXPECT_EQ(one.get(F("ua_K"), 0), 3.0);
  EXPECT_EQ(one.get(F("ua_K"), 1), 3.0);
  const FswTable each = with_fsw("[fsw]\nua_K = [1.0, 2.0]\n");
  EXPECT_EQ(each.get(F("ua_K"), 0), 1.0);
  EXPECT_EQ(each.get(F("ua_K"), 1), 2.0);
  expect_refused(base() + "[fsw]\nua_K = [1.0, 2.0, 3.0]\n", ScenarioError::Kind::wrong_type, "fsw.ua_K",
                 {"array of 2 numbers"});
}

TEST(FswTableTransform, WheelOff) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable t = with_fsw("[fsw]\ncontroller = \"underactuated\"\nwheel_disabled = 1\n");
  EXPECT_EQ(t.get(F("wheel_enabled"), 0), 1.0);
  EXPECT_EQ(t.get(F("wheel_enabled"), 1), 0.0);
  EXPECT_EQ(t.get(F("wheel_enabled"), 2), 1.0);
  EXPECT_EQ(t.get(F("wheel_enabled"), 3), 0.0);
  EXPECT_EQ(t.origin(F("wheel_enabled"), 1).key, "fsw.wheel_disabled");
  using K = ScenarioError::Kind;
  expect_refused(base() + "[fsw]\ncontroller = \"underactuated\"\nwheel_disabled = 3\n", K::out_of_range,
                 "fsw.wheel_disabled", {"3", "[0, 2]"});
  expect_refused(base() + "[fsw]\ncontroller = \"underactuated\"\nwheel_disabled = -1\n", K::out_of_range,
                 "fsw.wheel_disabled", {"-1", "[0, 2]"});
  expect_refused(base() + "[fsw]\ncontroller = \"underactuated\"\nwheel_disabled = 1.0\n", K::wrong_type,
                 "fsw.wheel_disabled");
  // A 4-wheel model accepts index 3, and PD keeps 3 spanning wheels.
  const FswTable p = table_of(read(kScen + "/pyramid4_pd_mekf_2hz.toml") + "wheel_disabled = 3\n");
  EXPECT_EQ(p.get(F("wheel_enabled"), 3), 0.0);
}

TEST(FswTableTransform, ControllerShorthandsAndAliases) {
  RecordProperty("req", "SIM-TBL-01");
  int32_t ua = -1;
  ASSERT_EQ(adcs_table_enum_value(F("controller"), "underactuated", &ua), 0);
  for (const char* law : {"horri_palmer", "proposed", "cnbq", "hybrid"}) {
    const FswTable t = with_fsw(std::string("[fsw]\ncontroller = \"") + law + "\"\nwheel_disabled = 2\n");
    int32_t want = -1;
    ASSERT_EQ(adcs_table_enum_value(F("ua_law"), law, &want), 0);
    EXPECT_EQ(t.get(F("controller")), ua) << law;
    EXPECT_EQ(t.get(F("ua_law")), want) << law;
    EXPECT_EQ(t.origin(F("ua_law")).key, "fsw.controller");
  }
  EXPECT_EQ(with_fsw("[fsw]\ncontroller = \"proposed\"\n").get(F("ua_law")),
            with_fsw("[fsw]\ncontroller = \"cnbq\"\n").get(F("ua_law")));
  // The same law twice is fine; two different laws conflict, whatever the order.
  EXPECT_NO_THROW((void)with_fsw("[fsw]\ncontroller = \"hybrid\"\nua_law = \"hybrid\"\n"));
  using K = ScenarioError::Kind;
  expect_refused(base() + "[fsw]\ncontroller = \"hybrid\"\nua_law = \"cnbq\"\n", K::invalid, "fsw.ua_law",
                 {"fsw.controller", "hybrid", "cnbq"});
  expect_refused(base() + "[fsw]\nua_law = \"cnbq\"\ncontroller = \"hybrid\"\n", K::invalid, "fsw.controller",
                 {"fsw.ua_law", "hybrid", "cnbq"});
  // ki = robust_pid_ki
  EXPECT_EQ(with_fsw("[fsw]\nki = 100.0\n").get(F("robust_pid_ki")), 100.0);
  EXPECT_EQ(with_fsw("[fsw]\nki = 100.0\n").origin(F("robust_pid_ki")).key, "fsw.ki");
  expect_refused(base() + "[fsw]\nki = 100.0\nrobust_pid_ki = 200.0\n", K::invalid, "fsw.robust_pid_ki",
                 {"fsw.ki", "100", "200"});
  // The shorthand: underactuated with that law, and the wheel left out.
  const FswTable hp = with_fsw("[fsw]\ncontroller = \"horri_palmer\"\nwheel_disabled = 2\n");
  EXPECT_EQ(hp.get(F("controller")), 4.0);  // underactuated
  EXPECT_EQ(hp.get(F("ua_law")), 0.0);      // horri_palmer
  EXPECT_EQ(hp.get(F("wheel_enabled"), 2), 0.0);
}

TEST(FswTableTransform, NamesBooleansAndIntegers) {
  RecordProperty("req", "SIM-TBL-01");
  const FswTable t = with_fsw(
      "[fsw]\nestimator = \"ekf_as_published\"\nfdir_enabled = false\nua_axis = \"y\"\nekf_max_rejects = 7\n"
      "ekf_Q_diag = [1e-12, 2e-12, 3e-12, 0]\ntable_scrub_bytes = 64\n");
  EXPECT_EQ(t.get(F("estimator")), 2.0);
  EXPECT_EQ(t.get(F("fdir_enabled")), 0.0);
  EXPECT_EQ(t.get(F("ua_axis")), 1.0);
  EXPECT_EQ(t.get(F("ekf_max_rejects")), 7.0);
  EXPECT_EQ(t.get(F("ekf_Q_diag"), 2), 3e-12);
  EXPECT_EQ(t.get(F("ekf_Q_diag"), 3), 0.0);
  EXPECT_EQ(t.get(F("table_scrub_bytes")), 64.0);
  using K = ScenarioError::Kind;
  expect_refused(base() + "[fsw]\nestimator = 1\n", K::wrong_type, "fsw.estimator", {"raw, ekf"});
  expect_refused(base() + "[fsw]\nestimator = \"kalman\"\n", K::out_of_range, "fsw.estimator",
                 {"'kalman'", "raw, ekf, ekf_as_published, mekf"});
  expect_refused(base() + "[fsw]\ncontroller = \"lqr\"\n", K::out_of_range, "fsw.controller",
                 {"'lqr'", "pd", "horri_palmer"});
  expect_refused(base() + "[fsw]\nfdir_enabled = 1\n", K::wrong_type, "fsw.fdir_enabled", {"boolean"});
  expect_refused(base() + "[fsw]\nekf_max_rejects = 7.5\n", K::wrong_type, "fsw.ekf_max_rejects", {"7.5"});
  expect_refused(base() + "[fsw]\nkp = \"one\"\n", K::wrong_type, "fsw.kp", {"number"});
  expect_refused(base() + "[fsw]\nkp = [1.0]\n", K::wrong_type, "fsw.kp", {"number"});
  expect_refused(base() + "[fsw]\nq_ref = [0.0, 0.0, 1.0]\n", K::wrong_type, "fsw.q_ref", {"array of 4 numbers"});
}

// ---- refusals with file, key, value and bound ----------------------------------------------------------------

TEST(FswTableRefusal, BoundsOfFswKeys) {
  RecordProperty("req", "SIM-TBL-01");
  using K = ScenarioError::Kind;
  expect_refused(base() + "[fsw]\nkd = 2000.0\n", K::out_of_range, "fsw.kd", {"2000", "[0, 1000]", "1/s", "line"});
  expect_refused(base() + "[fsw]\nkp = -1.0\n", K::out_of_range, "fsw.kp", {"-1", "[0, 1000]"});
  // converted keys: the value as written, the stored value, both bounds
  expect_refused(base() + "[fsw]\nrd_enter_deg_s = 1000.0\n", K::out_of_range, "fsw.rd_enter_deg_s",
                 {"value 1000", "17.45", "[1e-06, 10] rad/s", "572.957795"});
  expect_refused(base() + "[fsw]\nmekf_att_noise_deg = [0.002, 0.002, 100.0]\n", K::out_of_range,
                 "fsw.mekf_att_noise_deg", {"value 100", "[2]", "[1e-30, 1] rad^2", "57.2957795"});
  expect_refused(base() + "[fsw]\nfdir_persist_s = 100000.0\n", K::out_of_range, "fsw.fdir_persist_s",
                 {"value 100000", "10000000", "[1, 1000000] steps", "10000]"});
  expect_refused(base() + "[fsw]\nst_outage_s = 0.0\n", K::out_of_range, "fsw.st_outage_s", {"= 0", "[1, 1e+09] us"});
  expect_refused(base() + "[fsw]\nst_outage_s = 1e300\n", K::out_of_range, "fsw.st_outage_s", {"1e+300", "1e+09"});
  expect_refused(base() + "[fsw]\nrobust_pd_kp2 = 0.0\n", K::out_of_range, "fsw.robust_pd_kp2", {"(0, 1e+12]"});
  expect_refused(base() + "[fsw]\nkd = nan\n", K::out_of_range, "fsw.kd", {"nan", "not a finite number"});
  expect_refused(base() + "[fsw]\nekf_max_rejects = 0\n", K::out_of_range, "fsw.ekf_max_rejects", {"[1, 100000]"});
  expect_refused(base() + "[fsw]\nq_ref = [0.0, 0.0, 0.1, 1.0]\n", K::out_of_range, "fsw.q_ref",
                 {"norm 1.00498", "1e-06"});
}

TEST(FswTableRefusal, BoundsOfTheModel) {
  RecordProperty("req", "SIM-TBL-01");
  using K = ScenarioError::Kind;
  // second wheel's torque beyond the table's 10 N m
  std::string s = base();
  const std::size_t w1 = s.find("axis_B = [0.0, 1.0, 0.0]");
  s.replace(s.find("torque_max_Nm = 2.0e-3", w1), 22, "torque_max_Nm = 20.0");
  expect_refused(s, K::out_of_range, "actuators.wheel[1].torque_max_Nm", {"= 20", "[1e-09, 10] N m", "line"});
  expect_refused(replace(base(), "inertia_kg_m2 = [0.1521, 0.1521, 0.0375]", "inertia_kg_m2 = [2.0e6, 2.0e6, 1.0e6]"),
                 K::out_of_range, "spacecraft.inertia_kg_m2", {"2000000", "1000000] kg m^2"});
  expect_refused(base() + "[fsw.model]\ninertia_kg_m2 = [2.0e6, 2.0e6, 1.0e6]\n", K::out_of_range,
                 "fsw.model.inertia_kg_m2", {"2000000", "1000000]"});
  expect_refused(base() + "[fsw.model]\n[[fsw.model.wheel]]\naxis_B = [1.0, 0.0, 0.0]\ntorque_max_Nm = 50.0\n",
                 K::out_of_range, "fsw.model.wheel[0].torque_max_Nm", {"50", "10] N m"});
  expect_refused(base() + "[fsw.model]\n[[fsw.model.wheel]]\naxis_B = [1.0, 0.0, 0.0]\nmomentum_max_Nms = 2000.0\n",
                 K::out_of_range, "fsw.model.wheel[0].momentum_max_Nms", {"2000", "1000] N m s"});
  // a closed-loop scenario without wheels
  const std::string no_wheels = base().substr(0, base().find("# Sinclair RW-0.03")) +
                                base().substr(base().find("# Sinclair S3S"));
  expect_refused(no_wheels, K::out_of_range, "actuators.wheel", {"n_wheels", "= 0", "[1, 4]"});
}

TEST(FswTableRefusal, WheelGeometry) {
  RecordProperty("req", "SIM-TBL-01");
  using K = ScenarioError::Kind;
  // zero axis (the plant's own check)
  expect_refused(replace(base(), "axis_B = [0.0, 1.0, 0.0]", "axis_B = [0.0, 0.0, 0.0]"), K::out_of_range,
                 "actuators.wheel[1].axis_B", {"non-zero"});
  // parallel and anti-parallel axes, in the plant description and in [fsw.model]
  expect_refused(replace(base(), "axis_B = [0.0, 0.0, 1.0]", "axis_B = [1.0, 0.005, 0.0]"), K::invalid,
                 "actuators.wheel[2].axis_B", {"parallel", "actuators.wheel[0].axis_B", "0.01"});
  expect_refused(base() + "[fsw.model]\n[[fsw.model.wheel]]\naxis_B = [0.0, 1.0, 0.0]\n[[fsw.model.wheel]]\n"
                          "axis_B = [0.0, 0.0, 1.0]\n[[fsw.model.wheel]]\naxis_B = [0.0, -1.0, 0.0]\n",
                 K::invalid, "fsw.model.wheel[2].axis_B", {"anti-parallel", "fsw.model.wheel[0].axis_B", "= 0,"});
  // 3-axis controllers need the enabled wheels to span 3 axes
  expect_refused(base() + "[fsw]\nwheel_disabled = 0\n", K::invalid, "fsw.wheel_disabled",
                 {"controller pd", "span 3 axes", "0.001"});
  expect_refused(base() + "[fsw]\ncontroller = \"robust_pid\"\nwheel_disabled = 2\n", K::invalid,
                 "fsw.wheel_disabled", {"controller robust_pid"});
  expect_refused(replace(base(), "axis_B = [0.0, 0.0, 1.0]", "axis_B = [1.0, 1.0, 0.0]"), K::invalid,
                 "actuators.wheel", {"span 3 axes", "3 enabled"});
  expect_refused(base() + "[fsw]\ncontroller = \"robust_pd\"\n[fsw.model]\n[[fsw.model.wheel]]\n"
                          "axis_B = [1.0, 0.0, 0.0]\n[[fsw.model.wheel]]\naxis_B = [0.0, 1.0, 0.0]\n",
                 K::invalid, "fsw.model.wheel", {"controller robust_pd", "2 enabled"});
  // ... the underactuated controller does not
  EXPECT_NO_THROW((void)with_fsw("[fsw]\ncontroller = \"underactuated\"\nwheel_disabled = 0\n"));
  EXPECT_NO_THROW((void)with_fsw("[fsw]\ncontroller = \"hybrid\"\n[fsw.model]\n[[fsw.model.wheel]]\n"
                                 "axis_B = [1.0, 0.0, 0.0]\n[[fsw.model.wheel]]\naxis_B = [0.0, 1.0, 0.0]\n"));
  // a skewed but spanning set is accepted
  EXPECT_NO_THROW((void)table_of(replace(base(), "axis_B = [0.0, 0.0, 1.0]", "axis_B = [1.0, 1.0, 0.1]")));
}

TEST(FswTableRefusal, TachometerLimitBelowAWheelMomentum) {
  RecordProperty("req", "SIM-TBL-01");
  using K = ScenarioError::Kind;
  const std::string big = replace(base(), "momentum_max_Nms = 30.0e-3", "momentum_max_Nms = 50.0e-3");
  expect_refused(big, K::invalid, "actuators.wheel[0].momentum_max_Nms", {"0.05", "h_meas_max_Nms = 0.036"});
  EXPECT_NO_THROW((void)table_of(big + "[fsw]\nh_meas_max_Nms = 0.06\n"));
  expect_refused(base() + "[fsw]\nh_meas_max_Nms = 0.02\n", K::invalid, "fsw.h_meas_max_Nms",
                 {"0.03", "actuators.wheel[0].momentum_max_Nms"});
}

TEST(FswTableRefusal, GyroFlagNeedsASimulatedGyro) {
  RecordProperty("req", "SIM-TBL-01");
  expect_refused(base() + "[fsw]\ngyro = true\n", ScenarioError::Kind::invalid, "fsw.gyro",
                 {"sensors.gyro.enabled"});
  const std::string with_gyro = replace(base(), "[sensors.tachometer]", "[sensors.gyro]\nenabled = true\n\n"
                                                                        "[sensors.tachometer]");
  EXPECT_EQ(table_of(with_gyro + "[fsw]\ngyro = true\n").get(F("gyro")), 1.0);
}

TEST(FswTableRefusal, UnknownAndMovedKeys) {
  RecordProperty("req", "SIM-TBL-01");
  using K = ScenarioError::Kind;
  expect_refused(base() + "[fsw]\nkp_gain = 1.0\n", K::unknown_key, "fsw.kp_gain", {"docs/table-reference.md"});
  expect_refused(base() + "[fsw]\ndt_s = 0.01\n", K::unknown_key, "fsw.dt_s");  // simulation.fsw_period_s
  expect_refused(base() + "[fsw]\nn_wheels = 3\n", K::unknown_key, "fsw.n_wheels");
  expect_refused(base() + "[fsw]\nmodel = 3\n", K::wrong_type, "fsw.model");
  expect_refused(base() + "[fsw]\nJ_diag = [0.1521, 0.1521, 0.0375]\n", K::unknown_key, "fsw.J_diag",
                 {"no longer an [fsw] key", "spacecraft.inertia_kg_m2", "[fsw.model]"});
  expect_refused(base() + "[fsw]\ntorque_max_Nm = 2.0e-3\n", K::unknown_key, "fsw.torque_max_Nm",
                 {"no longer an [fsw] key", "[[actuators.wheel]]", "[[fsw.model.wheel]]"});
  expect_refused(base() + "[fsw]\nh_max_Nms = 30.0e-3\n", K::unknown_key, "fsw.h_max_Nms",
                 {"no longer an [fsw] key", "momentum_max_Nms", "[[actuators.wheel]]", "[[fsw.model.wheel]]"});
}

// ---- the TOML of the table -------------------------------------------------------------------------------

TEST(FswTableToml, WrittenImageReadsBack) {
  RecordProperty("req", "SIM-TBL-01");
  const Scenario sc = load_scenario(kScen + "/pyramid4_pd_mekf_2hz.toml");
  const FswTable& t = *sc.fsw_table;
  const toml::table doc = toml::parse(t.toml(0));
  char crc[16];
  std::snprintf(crc, sizeof crc, "0x%08x", static_cast<unsigned>(t.crc()));
  EXPECT_EQ(doc["id"]["crc32"].value_or(std::string()), crc);
  EXPECT_EQ(doc["id"]["version"].value_or(-1), 0);
  EXPECT_EQ(doc["table"]["estimator"].value_or(std::string()), "mekf");
  EXPECT_EQ(doc["table"]["wheel_limit"].value_or(std::string()), "scale");
  EXPECT_EQ(doc["table"]["n_wheels"].value_or(0), 4);
  EXPECT_EQ(doc["table"]["J_B"][0][1].value_or(0.0), 0.004);
  EXPECT_EQ(doc["table"]["wheel_axis_B"][1][0].value_or(0.0), t.get(F("wheel_axis_B"), 3));
}

#ifdef ADCS_SIM_NODE_EXE
namespace {
int run_node(const std::string& args, std::string* out) {
  const std::string path = ::testing::TempDir() + "/adcs_fsw_table_out.toml";
  const int st = std::system((std::string(ADCS_SIM_NODE_EXE) + " " + args + " > " + path + " 2>/dev/null").c_str());
  if (out != nullptr) {
    *out = read(path);
  }
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

TEST(FswTableToml, SimNodePrintsTheResolvedTable) {
  RecordProperty("req", "SIM-TBL-01");
  for (const char* name : {"uys1_pd_mekf_2hz", "pyramid4_pd_mekf_2hz", "uys1_permuted_x1p5_pd_mekf_2hz"}) {
    const std::string path = kScen + "/" + name + ".toml";
    std::string out;
    EXPECT_EQ(run_node(path + " --print-fsw-table", &out), 0) << name;
    EXPECT_EQ(out, load_scenario(path).fsw_table->toml(1)) << name;  // sent as version 1
  }
  const std::string bad = ::testing::TempDir() + "/adcs_fsw_table_bad.toml";
  std::ofstream(bad) << base() << "[fsw]\nkd = 2000.0\n";
  EXPECT_EQ(run_node(bad + " --print-fsw-table", nullptr), 2);
  EXPECT_EQ(run_node(kScen + "/cbers4_open_loop.toml --print-fsw-table", nullptr), 2);
}
#endif
