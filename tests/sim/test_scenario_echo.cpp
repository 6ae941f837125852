// The echo of a loaded scenario (sim/scenario_echo.hpp, adcs_sim_node --echo): it parses for every shipped
// scenario; its keys are exactly the keys the loader read (Scenario::keys_read, written down by the loader's
// key-tracking views), so a key added to the loader without an echo entry fails here; its defaults are the keys
// read that the file did not give; its values read back bit for bit as the Scenario's and the table's; and the
// key table of docs/sim.md lists every key the loader reads.
#include "sim/scenario.hpp"
#include "sim/scenario_echo.hpp"

#include "adcs_table_meta.h"
#include "json_mini.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace adcs::sim;
using adcs::test::Json;

namespace {

const std::string kScen = ADCS_SCENARIO_DIR;
const std::string kData = ADCS_SIM_TEST_DATA;
const std::string kDocs = ADCS_DOCS_DIR;
const std::string kEvery = kData + "/echo_every_key.toml";

bool indexed_list(const std::string& k) { return k == "actuators.wheel" || k == "fsw.model.wheel"; }

/// Every scenario the tests know: the shipped ones and the test fixtures that load.
std::vector<std::string> scenario_files() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(kScen)) {
    if (e.path().extension() == ".toml") {
      out.push_back(e.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  out.push_back(kData + "/minimal.toml");
  out.push_back(kEvery);
  return out;
}

Json echo_of(const Scenario& sc) { return adcs::test::parse_json(echo_json(sc)); }

/// The echo's value of a key read: keys[k], or keys[L][i][m] for "L[i].m" of a list echoed as one key.
const Json* echoed(const Json& keys, const std::string& k) {
  if (keys.has(k)) {
    return &keys[k];
  }
  static const std::regex entry(R"(^(.*)\[([0-9]+)\]\.([^.\[\]]+)$)");
  std::smatch m;
  if (std::regex_match(k, m, entry) && keys.has(m[1]) && keys[m[1]].type == Json::Type::array) {
    const std::size_t i = std::stoul(m[2]);
    const Json& list = keys[m[1]];
    if (i < list.size() && list[i].type == Json::Type::object && list[i].has(m[3])) {
      return &list[i][m[3]];
    }
  }
  return nullptr;
}

std::vector<double> flat(const Json& v) {
  std::vector<double> out;
  if (v.type == Json::Type::array) {
    for (const Json& e : v.a) {
      const std::vector<double> sub = flat(e);
      out.insert(out.end(), sub.begin(), sub.end());
    }
  } else if (v.type == Json::Type::boolean) {
    out.push_back(v.b ? 1.0 : 0.0);
  } else {
    out.push_back(v.n);
  }
  return out;
}

std::vector<const Json*> flat_nodes(const Json& v) {
  std::vector<const Json*> out;
  if (v.type == Json::Type::array) {
    for (const Json& e : v.a) {
      const auto sub = flat_nodes(e);
      out.insert(out.end(), sub.begin(), sub.end());
    }
  } else {
    out.push_back(&v);
  }
  return out;
}

void expect_vec(const Json& v, const Vec3& want, const std::string& what) {
  ASSERT_EQ(v.type, Json::Type::array) << what;
  ASSERT_EQ(v.size(), 3U) << what;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(v[i].n, want(static_cast<Eigen::Index>(i))) << what << "[" << i << "] " << v[i].s;
  }
}

void expect_mat(const Json& v, const Mat3& want, const std::string& what) {
  ASSERT_EQ(v.type, Json::Type::array) << what;
  ASSERT_EQ(v.size(), 3U) << what << ": always 3x3";
  for (std::size_t r = 0; r < 3; ++r) {
    expect_vec(v[r], Vec3(want.row(static_cast<Eigen::Index>(r))), what + " row " + std::to_string(r));
  }
}

/// The structural checks every echo must pass (see the file comment).
void check_echo(const Scenario& sc, const std::string& file) {
  SCOPED_TRACE(file);
  const Json doc = echo_of(sc);
  ASSERT_EQ(doc.type, Json::Type::object);
  EXPECT_EQ(doc["scenario"].s, sc.file);
  const Json& keys = doc["keys"];
  ASSERT_FALSE(sc.keys_read.empty());

  // every key read is echoed
  std::map<std::string, std::set<std::size_t>> entries;  // list -> entry indices read
  static const std::regex entry(R"(^(.*)\[([0-9]+)\]\..*$)");
  for (const auto& [k, r] : sc.keys_read) {
    std::smatch m;
    if (std::regex_match(k, m, entry)) {
      entries[m[1]].insert(std::stoul(m[2]));
    }
  }
  for (const auto& [k, r] : sc.keys_read) {
    if (r.list) {
      if (!indexed_list(k)) {
        ASSERT_TRUE(keys.has(k)) << "list read but not echoed: " << k;
        EXPECT_EQ(keys[k].type, Json::Type::array) << k;
        EXPECT_EQ(keys[k].size(), entries[k].size()) << k << ": one echo entry per [[" << k << "]]";
      }
      continue;
    }
    EXPECT_NE(echoed(keys, k), nullptr) << "key read by the loader but not echoed: " << k;
  }
  // and nothing else is
  for (const auto& [k, v] : keys.o) {
    const auto it = sc.keys_read.find(k);
    EXPECT_TRUE(it != sc.keys_read.end()) << "echoed but never read by the loader: " << k;
    if (it != sc.keys_read.end() && it->second.list) {
      for (std::size_t i = 0; i < v.size(); ++i) {
        for (const auto& [m, mv] : v[i].o) {
          const std::string sub = k + "[" + std::to_string(i) + "]." + m;
          EXPECT_EQ(sc.keys_read.count(sub), 1U) << "echoed but never read by the loader: " << sub;
        }
      }
    }
  }
  // defaults: the keys read that the file did not give
  std::set<std::string> want_defaults;
  for (const auto& [k, r] : sc.keys_read) {
    if (!r.given && !(r.list && indexed_list(k))) {
      want_defaults.insert(k);
    }
  }
  std::set<std::string> defaults;
  for (const Json& d : doc["defaults"].a) {
    defaults.insert(d.s);
  }
  EXPECT_EQ(defaults, want_defaults);

  // the table, field by field, element by element
  if (!sc.fsw_table) {
    EXPECT_EQ(doc["fsw_table"].type, Json::Type::null);
    return;
  }
  const Json& table = doc["fsw_table"];
  ASSERT_EQ(table.size(), static_cast<std::size_t>(ADCS_TABLE_N_FIELDS));
  std::set<std::string> table_defaults;
  for (const Json& d : doc["fsw_table_defaults"].a) {
    table_defaults.insert(d.s);
  }
  for (int f = 0; f < static_cast<int>(ADCS_TABLE_N_FIELDS); ++f) {
    const char* name = adcs_table_meta[f].name;
    ASSERT_TRUE(table.has(name)) << name;
    const auto nodes = flat_nodes(table[name]);
    ASSERT_EQ(nodes.size(), adcs_table_field_info[f].count) << name;
    for (std::size_t e = 0; e < nodes.size(); ++e) {
      const double want = sc.fsw_table->get(f, static_cast<int>(e));
      const Json& v = *nodes[e];
      if (v.type == Json::Type::string) {
        int32_t value = -1;
        ASSERT_EQ(adcs_table_enum_value(f, v.s.c_str(), &value), 0) << name << " " << v.s;
        EXPECT_EQ(static_cast<double>(value), want) << name;
      } else if (v.type == Json::Type::boolean) {
        EXPECT_EQ(v.b ? 1.0 : 0.0, want) << name;
      } else {
        EXPECT_EQ(v.n, want) << name << "[" << e << "] " << v.s;
      }
    }
    EXPECT_EQ(table_defaults.count(name), sc.fsw_table->is_default(f) ? 1U : 0U) << name;
  }
}

TEST(ScenarioEcho, EveryScenarioEchoesExactlyTheKeysTheLoaderRead) {
  RecordProperty("req", "SIM-SCN-02");
  for (const std::string& file : scenario_files()) {
    check_echo(load_scenario(file), file);
  }
}

TEST(ScenarioEcho, KeysReadSayWhetherTheFileGaveThem) {
  RecordProperty("req", "SIM-SCN-02");
  const Scenario sc = load_scenario(kData + "/minimal.toml");
  EXPECT_TRUE(sc.keys_read.at("simulation.duration_s").given);
  EXPECT_FALSE(sc.keys_read.at("simulation.seed").given);
  EXPECT_TRUE(sc.keys_read.at("actuators.wheel").given);
  EXPECT_TRUE(sc.keys_read.at("actuators.wheel").list);
  EXPECT_TRUE(sc.keys_read.at("actuators.wheel[2].axis_B").given);
  EXPECT_FALSE(sc.keys_read.at("actuators.wheel[2].h0_Nms").given);
  EXPECT_FALSE(sc.keys_read.at("faults.wheel").given);  // an absent list is read too: it is empty
  EXPECT_FALSE(sc.keys_read.at("sensors.star_tracker.exclusion_box.axes").given);
  EXPECT_EQ(sc.keys_read.count("sensors"), 0U) << "a table is not a key; its keys are";
  EXPECT_EQ(sc.keys_read.count("fsw.kd"), 0U) << "an [fsw] key is read only when given";
}

TEST(ScenarioEcho, ValuesReadBackBitForBit) {
  RecordProperty("req", "SIM-SCN-02");
  const Scenario sc = load_scenario(kEvery);
  const Json doc = echo_of(sc);
  const Json& k = doc["keys"];

  EXPECT_EQ(k["meta.description"].s, "every key, for the echo test \"quoted\"");
  EXPECT_EQ(k["meta.overrides"].size(), 2U);
  EXPECT_EQ(k["meta.overrides"][1].s, "initial.w_BN_B_deg_s=[0.1, 0.2, 0.3]");
  EXPECT_EQ(k["simulation.duration_s"].n, sc.duration_s);
  EXPECT_EQ(k["simulation.seed"].s, "9007199254740993") << "an integer, not a double";
  EXPECT_EQ(sc.seed, 9007199254740993ULL);
  expect_mat(k["spacecraft.inertia_kg_m2"], sc.inertia_nominal, "spacecraft.inertia_kg_m2");
  expect_mat(k["faults.true_inertia_kg_m2"], sc.plant.inertia, "faults.true_inertia_kg_m2");
  EXPECT_EQ(k["faults.true_inertia_kg_m2"][1][1].n, 0.26) << "3 numbers: the diagonal of a 3x3";

  // normalised as the plant uses them
  expect_vec(k["actuators.wheel[0].axis_B"], sc.plant.wheels[0].axis_B, "axis_B");
  EXPECT_NEAR(Vec3(flat(k["actuators.wheel[0].axis_B"]).data()).norm(), 1.0, 1e-15);
  EXPECT_EQ(k["actuators.wheel[3].torque_max_Nm"].n, 2.4e-3);
  const std::vector<double> q = flat(k["initial.q_BN"]);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(q[static_cast<std::size_t>(i)], sc.q0_BN(i));
  }
  EXPECT_NE(q[3], 1.0e-7) << "the loader's normalised quaternion, not the file's";
  EXPECT_EQ(k["sensors.star_tracker.exclusion_box.axes"].size(), 2U);
  EXPECT_EQ(k["sensors.star_tracker.exclusion_box.axes"][0].s, "x");
  EXPECT_EQ(k["sensors.star_tracker.exclusion_box.axes"][1].s, "z");
  EXPECT_EQ(k["openloop.torque_csv"].s, sc.torque_csv) << "the resolved path";

  // converted keys: the file's value, which times the key's factor is exactly the model's value
  const std::vector<double> w = flat(k["initial.w_BN_B_deg_s"]);
  EXPECT_EQ(w, (std::vector<double>{0.1, 0.2, 0.3}));
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(w[static_cast<std::size_t>(i)] * kDeg, sc.w0_BN_B(i));
  }
  EXPECT_EQ(k["sensors.star_tracker.rate_hz"].n, 5.0);
  EXPECT_EQ(k["sensors.gyro.arw_deg_rt_h"].n * kDeg / 60.0, sc.gyro.arw_rad_rt_s);
  const Json& profile = k["environment.profile"][0];
  EXPECT_EQ(profile["kind"].s, "sinusoid");
  EXPECT_EQ(profile["phase_deg"].n, 45.0);
  EXPECT_EQ(profile["phase_deg"].n * kDeg, sc.plant.environment.profiles[0].phase_rad);

  // lists of events: one entry per [[...]] as the file grouped it
  ASSERT_EQ(k["faults.wheel"].size(), 1U);
  EXPECT_EQ(flat(k["faults.wheel"][0]["wheels"]), (std::vector<double>{2.0, 0.0}));
  EXPECT_EQ(k["faults.wheel"][0]["mode"].s, "stuck");
  EXPECT_EQ(k["faults.wheel"][0]["time_s"].n, 1.0);
  EXPECT_EQ(k["faults.wheel_bias"][0]["bias_Nm"].n, 4.0e-4);
  EXPECT_EQ(k["faults.star_tracker_outage"][0]["end_s"].n, 0.6);

  // [fsw]: as written (the key's unit); [fsw.model]: as the table holds it
  EXPECT_EQ(k["fsw.kd"].n, 3.0);
  EXPECT_EQ(k["fsw.estimator"].s, "mekf");
  EXPECT_TRUE(k["fsw.gyro"].b);
  EXPECT_EQ(flat(k["fsw.ua_K"]), (std::vector<double>{12.0, 12.0})) << "a broadcast number, per element";
  EXPECT_EQ(k["fsw.robust_pd_Kp1"].size(), 3U) << "[diagonal, off-diagonal]: the 3x3 it means";
  EXPECT_EQ(k["fsw.robust_pd_Kp1"][2][0].n, -196900.0);
  EXPECT_EQ(k["fsw.wheel_disabled"].n, 3.0);
  EXPECT_EQ(k["fsw.rd_enter_deg_s"].n, 15.0);
  EXPECT_EQ(doc["fsw_table"]["rd_enter_rad_s"].n, sc.fsw_table->get(fsw_field("rd_enter_rad_s")));
  EXPECT_EQ(doc["fsw_table"]["kd"].n, 3.0);
  EXPECT_EQ(flat(k["fsw.model.inertia_kg_m2"])[4], 0.25);
  expect_vec(k["fsw.model.wheel[1].axis_B"], Vec3(0.0, 1.0, 0.0), "fsw.model.wheel[1].axis_B");
  EXPECT_EQ(k["fsw.model.wheel[0].torque_max_Nm"].n, 2.1e-3) << "taken from actuators.wheel[0]";
  EXPECT_EQ(k["fsw.model.wheel[1].torque_max_Nm"].n, 1.9e-3);

  std::set<std::string> defaults;
  for (const Json& d : doc["defaults"].a) {
    defaults.insert(d.s);
  }
  EXPECT_EQ(defaults.count("fsw.model.wheel[0].torque_max_Nm"), 1U);
  EXPECT_EQ(defaults.count("fsw.model.wheel[1].torque_max_Nm"), 0U);
  EXPECT_EQ(defaults.count("actuators.wheel[1].h0_Nms"), 1U);
  EXPECT_EQ(defaults.count("simulation.seed"), 0U);
  EXPECT_EQ(doc["fsw_table_defaults"].size() < ADCS_TABLE_N_FIELDS, true);
}

TEST(ScenarioEcho, DefaultsOfAShippedScenario) {
  RecordProperty("req", "SIM-SCN-02");
  const Scenario sc = load_scenario(kScen + "/uys1_pd_ekf.toml");
  const Json doc = echo_of(sc);
  std::set<std::string> defaults;
  for (const Json& d : doc["defaults"].a) {
    defaults.insert(d.s);
  }
  EXPECT_EQ(defaults.count("sensors.gyro.enabled"), 1U);
  EXPECT_EQ(defaults.count("faults.wheel"), 1U);
  EXPECT_EQ(defaults.count("simulation.duration_s"), 0U);
  EXPECT_FALSE(doc["keys"]["sensors.gyro.enabled"].b);
  EXPECT_EQ(doc["keys"]["faults.wheel"].size(), 0U);
}

TEST(ScenarioEcho, AConvertedValueChangedWithoutItsKeyIsRefused) {
  RecordProperty("req", "SIM-SCN-02");
  Scenario sc = load_scenario(kScen + "/uys1_pd_ekf.toml");
  sc.w0_BN_B(1) *= 2.0;  // a dispersion applied to the model's value only: the echo must not hide it
  EXPECT_THROW((void)echo_json(sc), std::logic_error);
  sc.key_units.w0_BN_B_deg_s(1) *= 2.0;
  EXPECT_NO_THROW((void)echo_json(sc));
}

/// The keys of docs/sim.md's table "Scenario keys" ("…k" continues the table of the key above; "[[L]] `k`" is
/// an entry's key, written "L[].k"; the lists themselves "L").
std::set<std::string> documented_keys() {
  std::ifstream f(kDocs + "/sim.md");
  std::string line;
  bool in = false;
  std::set<std::string> keys;
  std::string table;  // the table of the last full key ("environment.orbit", "actuators.wheel[]")
  static const std::regex tick("`([^`]*)`");
  while (std::getline(f, line)) {
    if (line.rfind("## ", 0) == 0) {
      in = (line == "## Scenario keys");
      continue;
    }
    if (!in || line.rfind("| `", 0) != 0) {
      continue;
    }
    const std::string cell = line.substr(1, line.find('|', 1) - 1);
    std::string list;
    for (auto it = std::sregex_iterator(cell.begin(), cell.end(), tick); it != std::sregex_iterator(); ++it) {
      const std::string t = (*it)[1];
      if (t.rfind("[[", 0) == 0) {
        list = t.substr(2, t.size() - 4);
        keys.insert(list);
        table = list + "[]";
      } else if (t.rfind("[", 0) == 0) {
        // [fsw], [fsw.model]: the FSW table's keys (table-reference.md)
      } else if (t.rfind("\u2026", 0) == 0) {
        keys.insert(table + "." + t.substr(std::string("\u2026").size()));
      } else if (!list.empty()) {
        keys.insert(list + "[]." + t);
      } else {
        keys.insert(t);
        table = t.substr(0, t.rfind('.'));
      }
    }
  }
  return keys;
}

TEST(ScenarioEcho, DocsListEveryKeyTheLoaderReads) {
  RecordProperty("req", "SIM-SCN-02");
  const std::set<std::string> docs = documented_keys();
  ASSERT_GT(docs.size(), 50U);
  const Scenario sc = load_scenario(kEvery);
  std::set<std::string> read;
  static const std::regex index(R"(\[[0-9]+\])");
  for (const auto& [k, r] : sc.keys_read) {
    if (k.rfind("fsw.", 0) != 0) {  // [fsw], [fsw.model]: docs/table-reference.md and "The FSW table"
      read.insert(std::regex_replace(k, index, "[]"));
    }
  }
  for (const std::string& k : read) {
    EXPECT_EQ(docs.count(k), 1U) << "read by the loader, not in docs/sim.md's key table: " << k;
  }
  for (const std::string& k : docs) {
    EXPECT_EQ(read.count(k), 1U) << "in docs/sim.md's key table, not read from " << kEvery << ": " << k;
  }
}

}  // namespace

#ifdef ADCS_SIM_NODE_EXE
namespace {

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

int run_node(const std::string& args) {
  const int st = std::system((std::string(ADCS_SIM_NODE_EXE) + " " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(ScenarioEcho, SimNodeWritesTheEchoOfTheScenarioItRuns) {
  RecordProperty("req", "SIM-SCN-02");
  const std::string echo = ::testing::TempDir() + "/adcs_echo.json";
  for (const char* name : {"uys1_wheel_fail_fdir", "uys1_pd_mekf_gyro_2hz"}) {
    const std::string path = kScen + "/" + name + ".toml";
    std::remove(echo.c_str());
    EXPECT_EQ(run_node(path + " --print-fsw-table --echo " + echo), 0) << name;
    EXPECT_EQ(read_file(echo), echo_json(load_scenario(path))) << name;
  }
  // with a run: written before it starts
  const std::string path = kData + "/minimal.toml";
  std::remove(echo.c_str());
  EXPECT_EQ(run_node(path + " --link inproc --echo " + echo), 0);
  EXPECT_EQ(read_file(echo), echo_json(load_scenario(path)));
  EXPECT_EQ(run_node(path + " --print-fsw-table --echo /nonexistent-dir/echo.json"), 2);
  EXPECT_EQ(run_node(path + " --print-fsw-table --echo"), 2) << "--echo needs a file";
}

}  // namespace
#endif
