#include "sim/scenario.hpp"

#include "fsw_table_resolve.hpp"
#include "scenario_toml.hpp"

#include <toml++/toml.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

namespace adcs::sim {

const char* to_string(ScenarioError::Kind k) {
  switch (k) {
    case ScenarioError::Kind::file_not_found: return "file not found";
    case ScenarioError::Kind::parse: return "TOML parse error";
    case ScenarioError::Kind::unknown_key: return "unknown key";
    case ScenarioError::Kind::wrong_type: return "wrong type";
    case ScenarioError::Kind::out_of_range: return "out of range";
    case ScenarioError::Kind::missing_key: return "missing key";
    case ScenarioError::Kind::invalid: return "invalid value";
  }
  return "error";
}

namespace {

std::string format_error(ScenarioError::Kind kind, const std::string& file, const std::string& key,
                         const std::string& detail) {
  std::string s = file.empty() ? std::string("<scenario>") : file;
  s += ": ";
  s += to_string(kind);
  if (!key.empty()) {
    s += " '" + key + "'";
  }
  if (!detail.empty()) {
    s += ": " + detail;
  }
  return s;
}

}  // namespace

ScenarioError::ScenarioError(Kind kind, std::string file, std::string key, const std::string& detail)
    : std::runtime_error(format_error(kind, file, key, detail)), kind_(kind), file_(std::move(file)),
      key_(std::move(key)) {}

std::int64_t Scenario::fsw_steps() const { return static_cast<std::int64_t>(std::llround(duration_s / fsw_period_s)); }

int Scenario::substeps() const { return static_cast<int>(std::llround(fsw_period_s / sim_dt_s)); }

Mat3 parallel_axis(const Mat3& J_cm, double mass, const Vec3& d) {
  return J_cm + mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
}

namespace {

using detail::Range;
using detail::Table;
using detail::check_multiple;
using Kind = ScenarioError::Kind;

Scenario parse_root(const toml::table& root, const std::string& file) {
  Scenario sc;
  sc.file = file;
  Table top(&root, "", &sc.file, &sc.keys_read);

  {
    Table t = top.sub("meta");
    sc.name = t.string("name", "");
    sc.description = t.string("description", "");
    // Written by the harness into scenario.resolved.toml: the scenario it was resolved from and the --set
    // overrides applied, so a run's scenario says where it came from (docs/harness.md).
    sc.source = t.string("source", "");
    if (const toml::node* n = t.take("overrides")) {
      const auto* a = n->as_array();
      if (a == nullptr) {
        t.fail(Kind::wrong_type, "overrides", "expected an array of \"KEY=VALUE\" strings", n);
      }
      for (const toml::node& e : *a) {
        const auto* str = e.as_string();
        if (str == nullptr) {
          t.fail(Kind::wrong_type, "overrides", "expected an array of \"KEY=VALUE\" strings", &e);
        }
        sc.overrides.push_back(str->get());
      }
    }
    t.finish();
  }
  {
    Table t = top.sub("simulation");
    sc.duration_s = t.number_req("duration_s", Range::positive(1e8));
    sc.fsw_period_s = t.number("fsw_period_s", 0.01, Range::positive(10.0));
    sc.sim_dt_s = t.number("sim_dt_s", 0.001, Range::positive(sc.fsw_period_s));
    check_multiple(t, "sim_dt_s", sc.fsw_period_s, sc.sim_dt_s, false);
    sc.seed = static_cast<std::uint64_t>(t.integer("seed", 1, 0, INT64_MAX));
    t.finish();
  }
  {
    Table t = top.sub("spacecraft");
    sc.spacecraft = t.string("name", "");
    sc.mass_kg = t.number("mass_kg", 0.0, Range::closed(0.0, 1e7));
    sc.inertia_nominal = t.inertia("inertia_kg_m2", Mat3::Identity(), true);
    t.finish();
  }
  sc.plant.inertia = sc.inertia_nominal;

  {
    Table t = top.sub("actuators");
    std::vector<Table> wheels = t.tables("wheel");
    if (wheels.size() > static_cast<std::size_t>(kMaxWheels)) {
      t.fail(Kind::out_of_range, "wheel", "at most 4 wheels", nullptr);
    }
    sc.plant.n_wheels = static_cast<int>(wheels.size());
    for (std::size_t i = 0; i < wheels.size(); ++i) {
      Table& w = wheels[i];
      WheelParams& p = sc.plant.wheels[i];
      if (!w.has("axis_B")) {
        w.fail(Kind::missing_key, "axis_B", "required spin axis", nullptr);
      }
      p.axis_B = w.unit3("axis_B", Vec3::Zero());
      p.spin_inertia = w.number_req("spin_inertia_kg_m2", Range::positive(1e3));
      p.torque_max = w.number_req("torque_max_Nm", Range::positive(1e5));
      p.momentum_max = w.number_req("momentum_max_Nms", Range::positive(1e6));
      p.coulomb_Nm = w.number("coulomb_Nm", 0.0, Range::closed(0.0, 1e3));
      p.viscous_Nms = w.number("viscous_Nms", 0.0, Range::closed(0.0, 1e3));
      p.motor_tau_s = w.number("motor_time_constant_s", 0.0, Range::closed(0.0, 100.0));
      p.h0_Nms = w.number("h0_Nms", 0.0, Range::closed(-p.momentum_max, p.momentum_max));
      w.finish();
    }
    t.finish();
  }
  const std::int64_t last_wheel = sc.plant.n_wheels - 1;

  {
    Table s = top.sub("sensors");
    {
      Table t = s.sub("star_tracker");
      StarTrackerParams& p = sc.star_tracker;
      p.enabled = t.boolean("enabled", true);
      p.rate_hz = t.number("rate_hz", 2.0, Range::positive(1.0 / sc.fsw_period_s + 1e-9));
      check_multiple(t, "rate_hz", 1.0 / p.rate_hz, sc.fsw_period_s, false);
      p.latency_s = t.number("latency_s", 0.0, Range::closed(0.0, 10.0));
      check_multiple(t, "latency_s", p.latency_s, sc.fsw_period_s, true);
      p.noise_enabled = t.boolean("noise_enabled", true);
      KeyUnits& u = sc.key_units;
      u.st_attitude_noise_deg = t.vec3("attitude_noise_deg", u.st_attitude_noise_deg, Range::closed(0.0, 10.0));
      p.attitude_noise_rad = u.st_attitude_noise_deg * kDeg;
      u.st_rate_noise_deg_s = t.vec3("rate_noise_deg_s", u.st_rate_noise_deg_s, Range::closed(0.0, 100.0));
      p.rate_noise_rad_s = u.st_rate_noise_deg_s * kDeg;
      p.datasheet_sigma = t.number("datasheet_sigma", 1.0, Range::closed(1.0, 6.0));
      p.q_SB = t.quat("q_SB", quat_identity());
      u.st_misalignment_deg = t.vec3("misalignment_deg", Vec3::Zero(), Range::closed(-10.0, 10.0));
      p.misalignment_rad = u.st_misalignment_deg * kDeg;
      u.st_sun_exclusion_half_angle_deg = t.number("sun_exclusion_half_angle_deg", 0.0, Range::closed(0.0, 90.0));
      p.sun_exclusion_half_angle_rad = u.st_sun_exclusion_half_angle_deg * kDeg;
      {
        Table b = t.sub("exclusion_box");
        p.box.enabled = b.boolean("enabled", b.present());
        if (const toml::node* n = b.take("axes")) {
          const auto* a = n->as_array();
          if (a == nullptr || a->empty()) {
            b.fail(Kind::wrong_type, "axes", "expected an array of \"x\", \"y\", \"z\"", n);
          }
          p.box.axes = {{false, false, false}};
          for (const toml::node& e : *a) {
            const auto* str = e.as_string();
            if (str == nullptr) {
              b.fail(Kind::wrong_type, "axes", "expected an array of \"x\", \"y\", \"z\"", &e);
            }
            const std::string v = str->get();
            if (v != "x" && v != "y" && v != "z") {
              b.fail(Kind::out_of_range, "axes", "'" + v + "' is not one of {x, y, z}", &e);
            }
            p.box.axes[static_cast<std::size_t>(v[0] - 'x')] = true;
          }
        }
        p.box.lo_deg = b.number("lo_deg", 0.5, Range::closed(-180.0, 180.0));
        p.box.hi_deg = b.number("hi_deg", 3.0, Range::closed(p.box.lo_deg, 180.0));
        p.box.use_abs = b.boolean("use_abs", false);
        b.finish();
      }
      t.finish();
    }
    {
      Table t = s.sub("gyro");
      GyroParams& g = sc.gyro;
      KeyUnits& u = sc.key_units;
      g.enabled = t.boolean("enabled", false);
      g.noise_enabled = t.boolean("noise_enabled", true);
      u.gyro_arw_deg_rt_h = t.number("arw_deg_rt_h", 0.0, Range::closed(0.0, 100.0));
      g.arw_rad_rt_s = u.gyro_arw_deg_rt_h * kDeg / 60.0;
      u.gyro_bias_instability_deg_h = t.number("bias_instability_deg_h", 0.0, Range::closed(0.0, 1e4));
      g.bias_instability_rad_s = u.gyro_bias_instability_deg_h * kDeg / 3600.0;
      g.bias_instability_tau_s = t.number("bias_instability_tau_s", 300.0, Range::positive(1e6));
      u.gyro_rrw_deg_h_rt_h = t.number("rrw_deg_h_rt_h", 0.0, Range::closed(0.0, 1e4));
      g.rrw_rad_s_rt_s = u.gyro_rrw_deg_h_rt_h * kDeg / 3600.0 / 60.0;
      u.gyro_bias_deg_h = t.vec3("bias_deg_h", Vec3::Zero(), Range::closed(-1e5, 1e5));
      g.bias0_rad_s = u.gyro_bias_deg_h * (kDeg / 3600.0);
      u.gyro_scale_factor_ppm = t.vec3("scale_factor_ppm", Vec3::Zero(), Range::closed(-1e5, 1e5));
      g.scale_factor = u.gyro_scale_factor_ppm * 1e-6;
      t.finish();
    }
    {
      Table t = s.sub("tachometer");
      sc.tachometer.enabled = t.boolean("enabled", true);
      sc.tachometer.noise_rad_s = t.number("noise_rad_s", 0.0, Range::closed(0.0, 1e3));
      sc.tachometer.quantum_rad_s = t.number("quantum_rad_s", 0.0, Range::closed(0.0, 1e3));
      t.finish();
    }
    s.finish();
  }

  {
    Table t = top.sub("environment");
    EnvironmentParams& e = sc.plant.environment;
    e.sun_N = t.unit3("sun_N", Vec3::UnitX());
    {
      Table o = t.sub("orbit");
      e.orbit.altitude_m = o.number("altitude_m", 700e3, Range::closed(100e3, 1e8));
      KeyUnits& u = sc.key_units;
      u.orbit_inclination_deg = o.number("inclination_deg", 98.0, Range::closed(0.0, 180.0));
      e.orbit.inclination_rad = u.orbit_inclination_deg * kDeg;
      u.orbit_raan_deg = o.number("raan_deg", 0.0, Range::closed(-360.0, 360.0));
      e.orbit.raan_rad = u.orbit_raan_deg * kDeg;
      u.orbit_arg_lat0_deg = o.number("arg_lat0_deg", 0.0, Range::closed(-360.0, 360.0));
      e.orbit.arg_lat0_rad = u.orbit_arg_lat0_deg * kDeg;
      o.finish();
    }
    {
      Table g = t.sub("gravity_gradient");
      e.gravity_gradient = g.boolean("enabled", false);
      g.finish();
    }
    {
      Table g = t.sub("srp");
      e.srp.enabled = g.boolean("enabled", false);
      e.srp.area_m2 = g.number("area_m2", e.srp.area_m2, Range::closed(0.0, 1e4));
      e.srp.reflectance = g.number("reflectance", e.srp.reflectance, Range::closed(0.0, 1.0));
      e.srp.normal_B = g.unit3("normal_B", e.srp.normal_B);
      e.srp.cp_minus_cg_B = g.vec3("cp_minus_cg_B_m", e.srp.cp_minus_cg_B, Range::closed(-100.0, 100.0));
      e.srp.solar_constant = g.number("solar_constant_W_m2", kSolarConstant, Range::closed(0.0, 1e5));
      g.finish();
    }
    {
      Table g = t.sub("magnetic");
      e.magnetic.enabled = g.boolean("enabled", false);
      e.magnetic.dipole_B = g.vec3("dipole_B_Am2", e.magnetic.dipole_B, Range::closed(-1e4, 1e4));
      e.magnetic.earth_moment = g.number("earth_moment_Tm3", kEarthDipole, Range::positive(1e18));
      sc.key_units.magnetic_tilt_deg = g.number("tilt_deg", 0.0, Range::closed(0.0, 180.0));
      e.magnetic.tilt_rad = sc.key_units.magnetic_tilt_deg * kDeg;
      g.finish();
    }
    {
      Table g = t.sub("drag");
      e.drag.enabled = g.boolean("enabled", false);
      e.drag.cd = g.number("cd", e.drag.cd, Range::closed(0.0, 10.0));
      e.drag.area_m2 = g.number("area_m2", e.drag.area_m2, Range::closed(0.0, 1e4));
      e.drag.cp_minus_cg_B = g.vec3("cp_minus_cg_B_m", e.drag.cp_minus_cg_B, Range::closed(-100.0, 100.0));
      e.drag.rho0_kg_m3 = g.number("rho0_kg_m3", e.drag.rho0_kg_m3, Range::closed(0.0, 10.0));
      e.drag.h0_m = g.number("h0_m", e.drag.h0_m, Range::closed(0.0, 1e8));
      e.drag.scale_height_m = g.number("scale_height_m", e.drag.scale_height_m, Range::positive(1e8));
      g.finish();
    }
    for (Table& pt : t.tables("profile")) {
      Profile pr;
      const std::string kind = pt.string("kind", "", {"constant", "sinusoid", "orbital_sinusoid"});
      if (kind.empty()) {
        pt.fail(Kind::missing_key, "kind", "required: constant | sinusoid | orbital_sinusoid", nullptr);
      }
      pr.kind = (kind == "constant") ? ProfileKind::constant
                                     : ((kind == "sinusoid") ? ProfileKind::sinusoid : ProfileKind::orbital_sinusoid);
      pr.amplitude_Nm = pt.vec3("torque_Nm", Vec3::Zero(), Range::closed(-1e5, 1e5));
      if (pr.kind == ProfileKind::sinusoid) {
        pr.period_s = pt.number_req("period_s", Range::positive(1e9));
      } else if (pr.kind == ProfileKind::orbital_sinusoid) {
        pr.period_s = pt.number("period_s", 0.0, Range::closed(0.0, 1e9));
      }
      const double phase_deg = pt.number("phase_deg", 0.0, Range::closed(-360.0, 360.0));
      sc.key_units.profile_phase_deg.push_back(phase_deg);
      pr.phase_rad = phase_deg * kDeg;
      pr.start_s = pt.number("start_s", 0.0, Range::closed(0.0, 1e9));
      pr.end_s = pt.number("end_s", 1e300, Range::closed(pr.start_s, 1e300));
      pt.finish();
      e.profiles.push_back(pr);
    }
    t.finish();
  }

  {
    Table t = top.sub("faults");
    sc.allow_nonphysical_inertia = t.boolean("allow_nonphysical_inertia", false);
    sc.plant.inertia = t.inertia("true_inertia_kg_m2", sc.inertia_nominal, false, !sc.allow_nonphysical_inertia);
    int entry = 0;
    for (Table& w : t.tables("wheel")) {
      const std::vector<std::int64_t> idx = w.integers("wheels", 0, last_wheel);
      const std::string mode = w.string("mode", "", {"none", "no_torque", "stuck"});
      if (mode.empty()) {
        w.fail(Kind::missing_key, "mode", "required: none | no_torque | stuck", nullptr);
      }
      const double time = w.number_req("time_s", Range::closed(0.0, 1e9));
      w.finish();
      for (std::int64_t i : idx) {
        WheelFaultEvent ev;
        ev.wheel = static_cast<int>(i);
        ev.time_s = time;
        ev.failure = (mode == "none") ? WheelFailure::none
                                      : ((mode == "stuck") ? WheelFailure::stuck : WheelFailure::no_torque);
        ev.entry = entry;
        sc.wheel_faults.push_back(ev);
      }
      ++entry;
    }
    entry = 0;
    for (Table& w : t.tables("wheel_bias")) {
      const std::vector<std::int64_t> idx = w.integers("wheels", 0, last_wheel);
      const double bias = w.number_req("bias_Nm", Range::closed(-1e4, 1e4));
      const double time = w.number("time_s", 0.0, Range::closed(0.0, 1e9));
      w.finish();
      for (std::int64_t i : idx) {
        sc.wheel_biases.push_back(WheelBiasEvent{static_cast<int>(i), time, bias, entry});
      }
      ++entry;
    }
    for (Table& w : t.tables("star_tracker_outage")) {
      TimeWindow win;
      win.start_s = w.number_req("start_s", Range::closed(0.0, 1e9));
      win.end_s = w.number_req("end_s", Range::closed(win.start_s, 1e9));
      w.finish();
      sc.star_tracker.outages.push_back(win);
    }
    t.finish();
  }

  {
    Table t = top.sub("initial");
    sc.q0_BN = t.quat("q_BN", quat_identity());
    sc.key_units.w0_BN_B_deg_s = t.vec3("w_BN_B_deg_s", Vec3::Zero(), Range::closed(-1e4, 1e4));
    sc.w0_BN_B = sc.key_units.w0_BN_B_deg_s * kDeg;
    t.finish();
  }

  {
    Table t = top.sub("openloop");
    const std::string csv = t.string("torque_csv", "");
    if (!csv.empty()) {
      const std::filesystem::path p(csv);
      sc.torque_csv = p.is_absolute() ? csv : (std::filesystem::path(file).parent_path() / p).string();
    }
    t.finish();
  }

  // The FSW's table: every scenario but an open-loop one (the FSW does not run there) unless it has [fsw].
  if (!top.has("openloop") || top.has("fsw")) {
    sc.fsw_table = detail::resolve_fsw_table(top, sc);
  }
  top.finish();
  return sc;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& file) {
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(Kind::parse, file, "",
                        std::string(e.description()) + " (line " + std::to_string(e.source().begin.line) + ")");
  }
  return parse_root(root, file);
}

std::string read_scenario_text(const std::string& path) {
  const std::string limit = std::to_string(kMaxScenarioBytes / 1024) + " KiB";
#if defined(__unix__) || defined(__APPLE__)
  // O_NONBLOCK: a FIFO opens at once (and is then refused) instead of waiting for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw ScenarioError(Kind::file_not_found, path, "", "cannot open scenario file");
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw ScenarioError(Kind::invalid, path, "", "not a regular file (a device, FIFO or folder is never read)");
  }
  std::string text;
  char buf[65536];
  while (true) {  // bounded: at most kMaxScenarioBytes + one buffer, whatever the file claims or grows to
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw ScenarioError(Kind::file_not_found, path, "", "cannot read scenario file: " + why);
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > kMaxScenarioBytes) {
      ::close(fd);
      throw ScenarioError(Kind::invalid, path, "", "larger than " + limit + ": not a scenario");
    }
  }
  ::close(fd);
  return text;
#else
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(Kind::file_not_found, path, "", "cannot open scenario file");
  std::string text(kMaxScenarioBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxScenarioBytes) throw ScenarioError(Kind::invalid, path, "", "larger than " + limit);
  return text;
#endif
}

Scenario load_scenario(const std::string& path) { return parse_scenario(read_scenario_text(path), path); }

}  // namespace adcs::sim
