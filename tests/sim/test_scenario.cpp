// Scenario loading and validation: every shipped scenario loads with the intended values; each kind of bad
// file gives its specific error naming the key and the file. Torque-table validation and the open-loop CLI.
#include "sim/io.hpp"
#include "sim/scenario.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

using namespace adcs::sim;

namespace {

const std::string kData = ADCS_SIM_TEST_DATA;
const std::string kScen = ADCS_SCENARIO_DIR;

void expect_error(const std::string& file, ScenarioError::Kind kind, const std::string& key) {
  const std::string path = kData + "/" + file;
  try {
    (void)load_scenario(path);
    FAIL() << file << ": no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_EQ(e.file(), path);
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(key), std::string::npos) << msg;
  }
}

void expect_csv_error(const std::string& file, int line, const std::string& fragment) {
  try {
    (void)TorqueTable::load(kData + "/" + file, 1);
    FAIL() << file << ": no error";
  } catch (const CsvError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
  }
}

int run(const std::string& cmd) {
  const int st = std::system((cmd + " 2>/dev/null").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace

TEST(Scenario, Uys1PdEkfValues) {
  RecordProperty("req", "SIM-SCN-01");
  const Scenario sc = load_scenario(kScen + "/uys1_pd_ekf.toml");
  EXPECT_EQ(sc.plant.n_wheels, 3);
  EXPECT_DOUBLE_EQ(sc.duration_s, 300.0);
  EXPECT_EQ(sc.fsw_steps(), 30000);
  EXPECT_EQ(sc.substeps(), 10);
  EXPECT_DOUBLE_EQ(sc.star_tracker.rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(sc.plant.wheels[1].torque_max, 2e-3);
  EXPECT_DOUBLE_EQ(sc.plant.wheels[1].momentum_max, 30e-3);
  EXPECT_LT((sc.q0_BN - Quat(0, 1, 0, 0)).norm(), 1e-15);
  EXPECT_NEAR(sc.w0_BN_B(1), 2.0 * kDeg, 1e-18);
  EXPECT_DOUBLE_EQ(sc.plant.inertia(0, 0), 0.1521);
  ASSERT_TRUE(sc.fsw_table.has_value());
  EXPECT_EQ(sc.fsw_table->get(ADCS_TF_ID_estimator), 1.0);   // ekf
  EXPECT_EQ(sc.fsw_table->get(ADCS_TF_ID_controller), 1.0);  // pd
  EXPECT_EQ(sc.fsw_table->get(ADCS_TF_ID_kp), 1.0);
  EXPECT_EQ(sc.fsw_table->get(ADCS_TF_ID_kd), 2.5);
  EXPECT_FALSE(sc.plant.environment.gravity_gradient);
  EXPECT_TRUE(sc.plant.environment.profiles.empty());
}

TEST(Scenario, AllShippedScenariosLoad) {
  RecordProperty("req", "SIM-SCN-01");
  const Scenario s2 = load_scenario(kScen + "/uys1_pd_ekf_2hz.toml");
  EXPECT_DOUBLE_EQ(s2.star_tracker.rate_hz, 2.0);
  const Scenario p = load_scenario(kScen + "/uys1_perturbed.toml");
  EXPECT_EQ(p.wheel_biases.size(), 3U);
  EXPECT_DOUBLE_EQ(p.wheel_biases[2].bias_Nm, 4e-4);
  EXPECT_EQ(p.plant.environment.profiles.size(), 2U);
  EXPECT_TRUE(p.star_tracker.box.enabled);
  EXPECT_DOUBLE_EQ(p.plant.inertia(1, 2), -0.15);
  EXPECT_DOUBLE_EQ(p.inertia_nominal(1, 2), 0.0);
  const Scenario pa = load_scenario(kScen + "/uys1_perturbed_as_published.toml");
  EXPECT_DOUBLE_EQ(pa.plant.inertia(1, 2), -0.0562);
  // Without the override the printed [001 4.5] matrix is rejected: it is not a rigid-body inertia.
  std::ifstream f(kScen + "/uys1_perturbed_as_published.toml");
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = ss.str();
  text.replace(text.find("allow_nonphysical_inertia = true"), 32, "allow_nonphysical_inertia = false");
  try {
    (void)parse_scenario(text, "as_published_strict.toml");
    FAIL() << "printed [001 4.5] inertia accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.kind(), ScenarioError::Kind::invalid);
    EXPECT_EQ(e.key(), "faults.true_inertia_kg_m2");
  }
  const Scenario c = load_scenario(kScen + "/cbers4_open_loop.toml");
  EXPECT_DOUBLE_EQ(c.plant.wheels[0].spin_inertia, 0.68);
  EXPECT_DOUBLE_EQ(c.plant.wheels[2].h0_Nms, 10.0);
  EXPECT_NE(c.torque_csv.find("cbers4_open_loop_torque.csv"), std::string::npos);
  const Scenario b = load_scenario(kScen + "/uys1_bench_env.toml");
  EXPECT_TRUE(b.plant.environment.gravity_gradient && b.plant.environment.srp.enabled &&
              b.plant.environment.magnetic.enabled && b.plant.environment.drag.enabled);
}

// [001 4.5] check: the printed matrix against the half-dimension parallel-axis shift it claims.
TEST(Scenario, MisalignedInertia45AgainstHalfDimensionShift) {
  RecordProperty("req", "SIM-SCN-01");
  const Mat3 J = Vec3(0.1521, 0.1521, 0.0375).asDiagonal();
  const Mat3 shifted = parallel_axis(J, 10.0, Vec3(0.075, 0.075, 0.2));
  Mat3 printed;
  printed << 0.6083, -0.15, -0.15, -0.15, 0.6083, -0.0562, -0.15, -0.0562, 0.15;
  // Diagonal and J13 agree to the printed 4 decimals ...
  EXPECT_NEAR(shifted(0, 0), printed(0, 0), 1e-4);
  EXPECT_NEAR(shifted(1, 1), printed(1, 1), 1e-4);
  EXPECT_NEAR(shifted(2, 2), printed(2, 2), 1e-4);
  EXPECT_NEAR(shifted(0, 2), printed(0, 2), 1e-4);
  // ... but J12 and J23 are swapped in the print.
  EXPECT_NEAR(shifted(0, 1), -0.05625, 1e-12);
  EXPECT_NEAR(shifted(1, 2), -0.15, 1e-12);
  EXPECT_NEAR(printed(0, 1), shifted(1, 2), 1e-4);
  EXPECT_NEAR(printed(1, 2), shifted(0, 1), 1e-3);
  const Scenario p = load_scenario(kScen + "/uys1_perturbed.toml");
  EXPECT_LT((p.plant.inertia - parallel_axis(Vec3(10.0 / 12 * 0.1825, 10.0 / 12 * 0.1825, 10.0 / 12 * 0.045).asDiagonal(),
                                              10.0, Vec3(0.075, 0.075, 0.2)))
                .cwiseAbs()
                .maxCoeff(),
            1e-6);
}

// REQ: each kind of bad file gives its specific error.
TEST(ScenarioValidation, UnknownKey) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_unknown_key.toml", ScenarioError::Kind::unknown_key, "initial.w_BN_B_rad_s");
}
TEST(ScenarioValidation, UnknownNestedKey) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_nested_unknown.toml", ScenarioError::Kind::unknown_key, "environment.drag.area");
}
TEST(ScenarioValidation, WrongType) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_wrong_type.toml", ScenarioError::Kind::wrong_type, "simulation.duration_s");
}
TEST(ScenarioValidation, OutOfRange) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_out_of_range.toml", ScenarioError::Kind::out_of_range, "actuators.wheel[0].torque_max_Nm");
}
TEST(ScenarioValidation, MissingKey) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_missing_key.toml", ScenarioError::Kind::missing_key, "spacecraft.inertia_kg_m2");
}
TEST(ScenarioValidation, ParseError) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_parse.toml", ScenarioError::Kind::parse, "");
}
TEST(ScenarioValidation, NonUnitQuaternion) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_quaternion.toml", ScenarioError::Kind::out_of_range, "initial.q_BN");
}
TEST(ScenarioValidation, NonPhysicalInertia) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_inertia_triangle.toml", ScenarioError::Kind::invalid, "spacecraft.inertia_kg_m2");
}
TEST(ScenarioValidation, FswEnumValue) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_fsw_estimator.toml", ScenarioError::Kind::out_of_range, "fsw.estimator");
}
TEST(ScenarioValidation, FswUnknownKey) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_fsw_unknown.toml", ScenarioError::Kind::unknown_key, "fsw.kp_gain");
}
TEST(ScenarioValidation, WheelIndexOutOfRange) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_wheel_index.toml", ScenarioError::Kind::out_of_range, "faults.wheel[0].wheels");
}
TEST(ScenarioValidation, SimStepMustDivideFswPeriod) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_dt_not_divisor.toml", ScenarioError::Kind::out_of_range, "simulation.sim_dt_s");
}
TEST(ScenarioValidation, StarTrackerPeriodMustBeMultipleOfFswPeriod) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("bad_star_rate.toml", ScenarioError::Kind::out_of_range, "sensors.star_tracker.rate_hz");
}
TEST(ScenarioValidation, MissingFile) {
  RecordProperty("req", "SIM-SCN-01");
  expect_error("does_not_exist.toml", ScenarioError::Kind::file_not_found, "");
}
TEST(ScenarioValidation, MinimalIsValid) {
  RecordProperty("req", "SIM-SCN-01");
  EXPECT_NO_THROW((void)load_scenario(kData + "/minimal.toml"));
}

TEST(TorqueTable, ParsesAndHoldsBetweenRows) {
  RecordProperty("req", "SIM-OL-01");
  const TorqueTable t = TorqueTable::load(kData + "/torque_ok.csv", 1);
  ASSERT_EQ(t.rows().size(), 3U);
  EXPECT_DOUBLE_EQ(t.at(0.0)[0], 1e-3);
  EXPECT_DOUBLE_EQ(t.at(0.49)[0], 1e-3);
  EXPECT_DOUBLE_EQ(t.at(0.5)[0], -1e-3);
  EXPECT_DOUBLE_EQ(t.at(0.99)[0], -1e-3);
  EXPECT_DOUBLE_EQ(t.at(5.0)[0], 0.0);
  std::istringstream late("0.2,1.0\n");
  EXPECT_DOUBLE_EQ(TorqueTable::parse(late, "late", 1).at(0.1)[0], 0.0);  // zero before the first row
}

TEST(TorqueTable, BadFilesNameTheLine) {
  RecordProperty("req", "SIM-OL-01");
  expect_csv_error("bad_columns.csv", 3, "columns");
  expect_csv_error("bad_number.csv", 3, "not a number");
  expect_csv_error("bad_time_order.csv", 4, "strictly increasing");
  expect_csv_error("bad_empty.csv", 0, "no data rows");
  expect_csv_error("bad_nonfinite.csv", 2, "not finite");
  expect_csv_error("missing.csv", 0, "cannot open");
  // Header with the wrong column count for the scenario's wheels.
  try {
    (void)TorqueTable::load(kData + "/torque_ok.csv", 3);
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_EQ(e.line(), 2);
  }
}

TEST(OpenLoopCli, ExitCodesAndOutput) {
  RecordProperty("req", "SIM-OL-01");
  const std::string exe = ADCS_OPENLOOP_EXE;
  const std::string out = ::testing::TempDir() + "/adcs_openloop_truth.csv";
  EXPECT_EQ(run(exe + " " + kScen + "/cbers4_open_loop.toml --out " + out), 0);
  std::ifstream in(out);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "t_s,q1,q2,q3,q4,wx_rad_s,wy_rad_s,wz_rad_s,h0_Nms,h1_Nms,h2_Nms");
  int rows = 0;
  std::string line;
  std::string last;
  while (std::getline(in, line)) {
    ++rows;
    last = line;
  }
  EXPECT_EQ(rows, 201);  // t = 0 .. 2 s every 10 ms
  // h = 10 + 12 * 0.5 + 24 * 1.5 = 52 N m s at t = 2 s.
  EXPECT_NEAR(std::stod(last.substr(last.rfind(',') + 1)), 52.0, 1e-9);
  EXPECT_EQ(run(exe), 2);
  EXPECT_EQ(run(exe + " " + kData + "/bad_unknown_key.toml --torque-csv " + kData + "/torque_ok.csv --out " + out), 3);
  EXPECT_EQ(run(exe + " " + kData + "/minimal.toml --torque-csv " + kData + "/bad_number.csv --out " + out), 4);
  EXPECT_EQ(run(exe + " " + kData + "/minimal.toml --torque-csv " + kData + "/torque_ok_3.csv --out /nonexistent/x.csv"), 5);
  EXPECT_EQ(run(exe + " " + kData + "/minimal.toml --out " + out), 2);  // no torque table anywhere
}
