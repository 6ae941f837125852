// The echo of a loaded scenario (sim/scenario_echo.hpp). Every key is written from the Scenario's own fields
// (what the models are built from), never from the file: tests/sim/test_scenario_echo.cpp checks that the keys
// written are exactly the keys the loader read (Scenario::keys_read), so a key added to the loader without an
// entry here fails there.
#include "sim/scenario_echo.hpp"

#include "adcs_table_meta.h"

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace adcs::sim {

namespace {

// The arrays of tables echoed key by key ("actuators.wheel[1].torque_max_Nm"): the spacecraft's equipment,
// whose entries a campaign disperses one by one. Every other array of tables (events, profiles) is one key
// whose value is the list of its entries.
constexpr const char* kIndexedLists[] = {"actuators.wheel", "fsw.model.wheel"};

std::string num(double v) {
  if (!std::isfinite(v)) {
    return "null";  // never from a loaded scenario (every number is range-checked); JSON has no inf/NaN
  }
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string str(const std::string& s) {
  std::string o = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += ch;
    } else if (c == '\n') {
      o += "\\n";
    } else if (c == '\t') {
      o += "\\t";
    } else if (c < 0x20U) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
      o += buf;
    } else {
      o += ch;
    }
  }
  return o + "\"";
}

std::string boolean(bool b) { return b ? "true" : "false"; }

std::string list(const std::vector<std::string>& items) {
  std::string o = "[";
  for (std::size_t i = 0; i < items.size(); ++i) {
    o += (i ? ", " : "") + items[i];
  }
  return o + "]";
}

template <typename V>
std::string vec(const V& v) {
  std::vector<std::string> items;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    items.push_back(num(v(i)));
  }
  return list(items);
}

std::string mat(const Mat3& m) { return list({vec(Vec3(m.row(0))), vec(Vec3(m.row(1))), vec(Vec3(m.row(2)))}); }

/// A JSON object in insertion order.
class Object {
 public:
  void add(const std::string& key, std::string value) {
    if (!seen_.insert(key).second) {
      throw std::logic_error("echo: key " + key + " written twice");
    }
    items_.emplace_back(key, std::move(value));
  }
  std::string json(const std::string& indent) const {
    if (items_.empty()) {
      return "{}";
    }
    std::string o = "{";
    for (std::size_t i = 0; i < items_.size(); ++i) {
      o += (i ? ",\n" : "\n") + indent + "  " + str(items_[i].first) + ": " + items_[i].second;
    }
    return o + "\n" + indent + "}";
  }
  std::string inline_json() const {
    std::string o = "{";
    for (std::size_t i = 0; i < items_.size(); ++i) {
      o += (i ? ", " : "") + str(items_[i].first) + ": " + items_[i].second;
    }
    return o + "}";
  }

 private:
  std::vector<std::pair<std::string, std::string>> items_;
  std::set<std::string> seen_;
};

/// The model's value must be the key's value times its factor, exactly as the loader computed it.
template <typename T>
void check_units(const char* key, const T& model, const T& from_key) {
  if (!(model == from_key)) {
    throw std::logic_error(std::string("echo: ") + key +
                           ": the model's value is not the key's value (Scenario::key_units) converted; the "
                           "Scenario was changed after loading without its key_units");
  }
}

void check_key_units(const Scenario& sc) {
  const KeyUnits& u = sc.key_units;
  const StarTrackerParams& st = sc.star_tracker;
  const GyroParams& g = sc.gyro;
  const EnvironmentParams& e = sc.plant.environment;
  check_units<Vec3>("sensors.star_tracker.attitude_noise_deg", st.attitude_noise_rad, u.st_attitude_noise_deg * kDeg);
  check_units<Vec3>("sensors.star_tracker.rate_noise_deg_s", st.rate_noise_rad_s, u.st_rate_noise_deg_s * kDeg);
  check_units<Vec3>("sensors.star_tracker.misalignment_deg", st.misalignment_rad, u.st_misalignment_deg * kDeg);
  check_units("sensors.star_tracker.sun_exclusion_half_angle_deg", st.sun_exclusion_half_angle_rad,
              u.st_sun_exclusion_half_angle_deg * kDeg);
  check_units("sensors.gyro.arw_deg_rt_h", g.arw_rad_rt_s, u.gyro_arw_deg_rt_h * kDeg / 60.0);
  check_units("sensors.gyro.bias_instability_deg_h", g.bias_instability_rad_s,
              u.gyro_bias_instability_deg_h * kDeg / 3600.0);
  check_units("sensors.gyro.rrw_deg_h_rt_h", g.rrw_rad_s_rt_s, u.gyro_rrw_deg_h_rt_h * kDeg / 3600.0 / 60.0);
  check_units<Vec3>("sensors.gyro.bias_deg_h", g.bias0_rad_s, u.gyro_bias_deg_h * (kDeg / 3600.0));
  check_units<Vec3>("sensors.gyro.scale_factor_ppm", g.scale_factor, u.gyro_scale_factor_ppm * 1e-6);
  check_units("environment.orbit.inclination_deg", e.orbit.inclination_rad, u.orbit_inclination_deg * kDeg);
  check_units("environment.orbit.raan_deg", e.orbit.raan_rad, u.orbit_raan_deg * kDeg);
  check_units("environment.orbit.arg_lat0_deg", e.orbit.arg_lat0_rad, u.orbit_arg_lat0_deg * kDeg);
  check_units("environment.magnetic.tilt_deg", e.magnetic.tilt_rad, u.magnetic_tilt_deg * kDeg);
  if (u.profile_phase_deg.size() != e.profiles.size()) {
    throw std::logic_error("echo: environment.profile: " + std::to_string(e.profiles.size()) + " profiles but " +
                           std::to_string(u.profile_phase_deg.size()) + " phases in key_units");
  }
  for (std::size_t i = 0; i < e.profiles.size(); ++i) {
    check_units("environment.profile[i].phase_deg", e.profiles[i].phase_rad, u.profile_phase_deg[i] * kDeg);
  }
  check_units<Vec3>("initial.w_BN_B_deg_s", sc.w0_BN_B, u.w0_BN_B_deg_s * kDeg);
}

const char* failure_name(WheelFailure f) {
  switch (f) {
    case WheelFailure::none: return "none";
    case WheelFailure::no_torque: return "no_torque";
    case WheelFailure::stuck: return "stuck";
  }
  return "none";
}

const char* profile_name(ProfileKind k) {
  switch (k) {
    case ProfileKind::constant: return "constant";
    case ProfileKind::sinusoid: return "sinusoid";
    case ProfileKind::orbital_sinusoid: return "orbital_sinusoid";
  }
  return "constant";
}

std::string wheel_list(const std::vector<int>& wheels) {
  std::vector<std::string> items;
  for (const int w : wheels) {
    items.push_back(std::to_string(w));
  }
  return list(items);
}

// ---- the FSW table ------------------------------------------------------------------------------------------

constexpr int kFields = static_cast<int>(ADCS_TABLE_N_FIELDS);

/// One stored element as fsw_table.toml writes it: a value name for an enum or bool, an integer, a number.
std::string table_element(const FswTable& t, int f, int e) {
  const adcs_table_field_info_t& fi = adcs_table_field_info[f];
  const double v = t.get(f, e);
  if (fi.kind == ADCS_TK_BOOL) {
    return boolean(v != 0.0);
  }
  if (fi.kind == ADCS_TK_ENUM && adcs_table_meta[f].enums[0] != '\0') {
    char name[64];
    return str(adcs_table_enum_name(f, static_cast<int32_t>(v), name, sizeof name));
  }
  if (fi.kind == ADCS_TK_INT || fi.kind == ADCS_TK_ENUM || fi.kind == ADCS_TK_TIME) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v));
    return buf;
  }
  return num(v);
}

/// Items in rows of 3 when there are 9 or 12 of them (matrices, wheel axes: as fsw_table.toml writes them).
std::string shaped(const std::vector<std::string>& items) {
  if (items.size() == 1) {
    return items[0];
  }
  if (items.size() != 9 && items.size() != 12) {
    return list(items);
  }
  std::vector<std::string> rows;
  for (std::size_t r = 0; r < items.size(); r += 3) {
    rows.push_back(list({items[r], items[r + 1], items[r + 2]}));
  }
  return list(rows);
}

std::string table_field(const FswTable& t, int f) {
  std::vector<std::string> items;
  for (int e = 0; e < static_cast<int>(adcs_table_field_info[f].count); ++e) {
    items.push_back(table_element(t, f, e));
  }
  return shaped(items);
}

/// An [fsw] key's value as written: its name, flag or numbers (one per element set; rows of 3 for a matrix).
std::string fsw_key_value(const FswKeyValue& kv) {
  if (kv.flag) {
    return boolean(*kv.flag);
  }
  if (!kv.name.empty()) {
    return str(kv.name);
  }
  std::vector<std::string> items;
  for (const double v : kv.numbers) {
    items.push_back(num(v));
  }
  return shaped(items);
}

/// [fsw.model] as the resolved table holds it: the keys it gave, or (for a wheel) took from [[actuators.wheel]].
void add_fsw_model(Object& k, const FswTable& t) {
  if (t.origin(ADCS_TF_ID_J_B, 0).key == "fsw.model.inertia_kg_m2") {
    Mat3 J;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        J(r, c) = t.get(ADCS_TF_ID_J_B, 3 * r + c);
      }
    }
    k.add("fsw.model.inertia_kg_m2", mat(J));
  }
  if (t.origin(ADCS_TF_ID_n_wheels).key != "fsw.model.wheel") {
    return;
  }
  const int n = static_cast<int>(t.get(ADCS_TF_ID_n_wheels));
  for (int i = 0; i < n; ++i) {
    const std::string base = "fsw.model.wheel[" + std::to_string(i) + "].";
    const Vec3 a(t.get(ADCS_TF_ID_wheel_axis_B, 3 * i), t.get(ADCS_TF_ID_wheel_axis_B, 3 * i + 1),
                 t.get(ADCS_TF_ID_wheel_axis_B, 3 * i + 2));
    k.add(base + "axis_B", vec(a));
    k.add(base + "torque_max_Nm", num(t.get(ADCS_TF_ID_wheel_torque_max_Nm, i)));
    k.add(base + "momentum_max_Nms", num(t.get(ADCS_TF_ID_wheel_h_max_Nms, i)));
  }
}

// ---- the scenario's keys ----------------------------------------------------------------------------------

void add_plant(Object& k, const Scenario& sc) {
  k.add("meta.name", str(sc.name));
  k.add("meta.description", str(sc.description));
  k.add("meta.source", str(sc.source));
  std::vector<std::string> ov;
  for (const std::string& o : sc.overrides) {
    ov.push_back(str(o));
  }
  k.add("meta.overrides", list(ov));

  k.add("simulation.duration_s", num(sc.duration_s));
  k.add("simulation.fsw_period_s", num(sc.fsw_period_s));
  k.add("simulation.sim_dt_s", num(sc.sim_dt_s));
  k.add("simulation.seed", std::to_string(sc.seed));

  k.add("spacecraft.name", str(sc.spacecraft));
  k.add("spacecraft.mass_kg", num(sc.mass_kg));
  k.add("spacecraft.inertia_kg_m2", mat(sc.inertia_nominal));

  for (int i = 0; i < sc.plant.n_wheels; ++i) {
    const WheelParams& w = sc.plant.wheels[static_cast<std::size_t>(i)];
    const std::string b = "actuators.wheel[" + std::to_string(i) + "].";
    k.add(b + "axis_B", vec(w.axis_B));
    k.add(b + "spin_inertia_kg_m2", num(w.spin_inertia));
    k.add(b + "torque_max_Nm", num(w.torque_max));
    k.add(b + "momentum_max_Nms", num(w.momentum_max));
    k.add(b + "coulomb_Nm", num(w.coulomb_Nm));
    k.add(b + "viscous_Nms", num(w.viscous_Nms));
    k.add(b + "motor_time_constant_s", num(w.motor_tau_s));
    k.add(b + "h0_Nms", num(w.h0_Nms));
  }

  const KeyUnits& u = sc.key_units;
  const StarTrackerParams& st = sc.star_tracker;
  k.add("sensors.star_tracker.enabled", boolean(st.enabled));
  k.add("sensors.star_tracker.rate_hz", num(st.rate_hz));
  k.add("sensors.star_tracker.latency_s", num(st.latency_s));
  k.add("sensors.star_tracker.noise_enabled", boolean(st.noise_enabled));
  k.add("sensors.star_tracker.attitude_noise_deg", vec(u.st_attitude_noise_deg));
  k.add("sensors.star_tracker.rate_noise_deg_s", vec(u.st_rate_noise_deg_s));
  k.add("sensors.star_tracker.datasheet_sigma", num(st.datasheet_sigma));
  k.add("sensors.star_tracker.q_SB", vec(st.q_SB));
  k.add("sensors.star_tracker.misalignment_deg", vec(u.st_misalignment_deg));
  k.add("sensors.star_tracker.sun_exclusion_half_angle_deg", num(u.st_sun_exclusion_half_angle_deg));
  k.add("sensors.star_tracker.exclusion_box.enabled", boolean(st.box.enabled));
  std::vector<std::string> axes;
  for (std::size_t i = 0; i < 3; ++i) {
    if (st.box.axes[i]) {
      axes.push_back(str(std::string(1, static_cast<char>('x' + i))));
    }
  }
  k.add("sensors.star_tracker.exclusion_box.axes", list(axes));
  k.add("sensors.star_tracker.exclusion_box.lo_deg", num(st.box.lo_deg));
  k.add("sensors.star_tracker.exclusion_box.hi_deg", num(st.box.hi_deg));
  k.add("sensors.star_tracker.exclusion_box.use_abs", boolean(st.box.use_abs));

  const GyroParams& g = sc.gyro;
  k.add("sensors.gyro.enabled", boolean(g.enabled));
  k.add("sensors.gyro.noise_enabled", boolean(g.noise_enabled));
  k.add("sensors.gyro.arw_deg_rt_h", num(u.gyro_arw_deg_rt_h));
  k.add("sensors.gyro.bias_instability_deg_h", num(u.gyro_bias_instability_deg_h));
  k.add("sensors.gyro.bias_instability_tau_s", num(g.bias_instability_tau_s));
  k.add("sensors.gyro.rrw_deg_h_rt_h", num(u.gyro_rrw_deg_h_rt_h));
  k.add("sensors.gyro.bias_deg_h", vec(u.gyro_bias_deg_h));
  k.add("sensors.gyro.scale_factor_ppm", vec(u.gyro_scale_factor_ppm));

  k.add("sensors.tachometer.enabled", boolean(sc.tachometer.enabled));
  k.add("sensors.tachometer.noise_rad_s", num(sc.tachometer.noise_rad_s));
  k.add("sensors.tachometer.quantum_rad_s", num(sc.tachometer.quantum_rad_s));

  const EnvironmentParams& e = sc.plant.environment;
  k.add("environment.sun_N", vec(e.sun_N));
  k.add("environment.orbit.altitude_m", num(e.orbit.altitude_m));
  k.add("environment.orbit.inclination_deg", num(u.orbit_inclination_deg));
  k.add("environment.orbit.raan_deg", num(u.orbit_raan_deg));
  k.add("environment.orbit.arg_lat0_deg", num(u.orbit_arg_lat0_deg));
  k.add("environment.gravity_gradient.enabled", boolean(e.gravity_gradient));
  k.add("environment.srp.enabled", boolean(e.srp.enabled));
  k.add("environment.srp.area_m2", num(e.srp.area_m2));
  k.add("environment.srp.reflectance", num(e.srp.reflectance));
  k.add("environment.srp.normal_B", vec(e.srp.normal_B));
  k.add("environment.srp.cp_minus_cg_B_m", vec(e.srp.cp_minus_cg_B));
  k.add("environment.srp.solar_constant_W_m2", num(e.srp.solar_constant));
  k.add("environment.magnetic.enabled", boolean(e.magnetic.enabled));
  k.add("environment.magnetic.dipole_B_Am2", vec(e.magnetic.dipole_B));
  k.add("environment.magnetic.earth_moment_Tm3", num(e.magnetic.earth_moment));
  k.add("environment.magnetic.tilt_deg", num(u.magnetic_tilt_deg));
  k.add("environment.drag.enabled", boolean(e.drag.enabled));
  k.add("environment.drag.cd", num(e.drag.cd));
  k.add("environment.drag.area_m2", num(e.drag.area_m2));
  k.add("environment.drag.cp_minus_cg_B_m", vec(e.drag.cp_minus_cg_B));
  k.add("environment.drag.rho0_kg_m3", num(e.drag.rho0_kg_m3));
  k.add("environment.drag.h0_m", num(e.drag.h0_m));
  k.add("environment.drag.scale_height_m", num(e.drag.scale_height_m));
  std::vector<std::string> profiles;
  for (std::size_t i = 0; i < e.profiles.size(); ++i) {
    const Profile& p = e.profiles[i];
    Object o;
    o.add("kind", str(profile_name(p.kind)));
    o.add("torque_Nm", vec(p.amplitude_Nm));
    if (p.kind != ProfileKind::constant) {  // a constant profile has no period (the loader refuses one)
      o.add("period_s", num(p.period_s));
    }
    o.add("phase_deg", num(u.profile_phase_deg[i]));
    o.add("start_s", num(p.start_s));
    o.add("end_s", num(p.end_s));
    profiles.push_back(o.inline_json());
  }
  k.add("environment.profile", list(profiles));

  k.add("faults.allow_nonphysical_inertia", boolean(sc.allow_nonphysical_inertia));
  k.add("faults.true_inertia_kg_m2", mat(sc.plant.inertia));
  std::vector<std::string> faults;
  for (std::size_t i = 0; i < sc.wheel_faults.size();) {  // the events of one entry, one per wheel
    const WheelFaultEvent& first = sc.wheel_faults[i];
    std::vector<int> wheels;
    for (; i < sc.wheel_faults.size() && sc.wheel_faults[i].entry == first.entry; ++i) {
      wheels.push_back(sc.wheel_faults[i].wheel);
    }
    Object o;
    o.add("wheels", wheel_list(wheels));
    o.add("mode", str(failure_name(first.failure)));
    o.add("time_s", num(first.time_s));
    faults.push_back(o.inline_json());
  }
  k.add("faults.wheel", list(faults));
  std::vector<std::string> biases;
  for (std::size_t i = 0; i < sc.wheel_biases.size();) {
    const WheelBiasEvent& first = sc.wheel_biases[i];
    std::vector<int> wheels;
    for (; i < sc.wheel_biases.size() && sc.wheel_biases[i].entry == first.entry; ++i) {
      wheels.push_back(sc.wheel_biases[i].wheel);
    }
    Object o;
    o.add("wheels", wheel_list(wheels));
    o.add("bias_Nm", num(first.bias_Nm));
    o.add("time_s", num(first.time_s));
    biases.push_back(o.inline_json());
  }
  k.add("faults.wheel_bias", list(biases));
  std::vector<std::string> outages;
  for (const TimeWindow& w : st.outages) {
    Object o;
    o.add("start_s", num(w.start_s));
    o.add("end_s", num(w.end_s));
    outages.push_back(o.inline_json());
  }
  k.add("faults.star_tracker_outage", list(outages));

  k.add("initial.q_BN", vec(sc.q0_BN));
  k.add("initial.w_BN_B_deg_s", vec(u.w0_BN_B_deg_s));

  k.add("openloop.torque_csv", str(sc.torque_csv));
}

bool indexed_list(const std::string& key) {
  for (const char* l : kIndexedLists) {
    if (key == l) {
      return true;
    }
  }
  return false;
}

}  // namespace

std::string echo_json(const Scenario& sc) {
  check_key_units(sc);
  Object keys;
  add_plant(keys, sc);
  if (sc.fsw_table) {
    add_fsw_model(keys, *sc.fsw_table);
    for (const auto& [key, kv] : sc.fsw_table->fsw_keys()) {
      keys.add(key, fsw_key_value(kv));
    }
  }
  std::vector<std::string> defaults;
  for (const auto& [key, r] : sc.keys_read) {
    if (!r.given && !(r.list && indexed_list(key))) {
      defaults.push_back(str(key));
    }
  }
  std::ostringstream o;
  o << "{\n  \"scenario\": " << str(sc.file) << ",\n  \"keys\": " << keys.json("  ") << ",\n  \"defaults\": "
    << list(defaults) << ",\n  \"fsw_table\": ";
  if (sc.fsw_table) {
    Object table;
    std::vector<std::string> table_defaults;
    for (int f = 0; f < kFields; ++f) {
      table.add(adcs_table_meta[f].name, table_field(*sc.fsw_table, f));
      if (sc.fsw_table->is_default(f)) {
        table_defaults.push_back(str(adcs_table_meta[f].name));
      }
    }
    o << table.json("  ") << ",\n  \"fsw_table_defaults\": " << list(table_defaults);
  } else {
    o << "null,\n  \"fsw_table_defaults\": []";
  }
  o << "\n}\n";
  return o.str();
}

}  // namespace adcs::sim
