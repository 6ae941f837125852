// Scenario files (TOML, toml++): every key, its type, unit and range are documented in docs/sim.md; the
// [fsw] keys are the FSW table's (docs/table-reference.md), resolved into Scenario::fsw_table.
// Unknown keys, wrong types, out-of-range values and missing files are ScenarioError exceptions that
// name the file and the dotted key.
#pragma once

#include "sim/fsw_table.hpp"
#include "sim/plant.hpp"
#include "sim/sensors.hpp"

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace adcs::sim {

class ScenarioError : public std::runtime_error {
 public:
  enum class Kind { file_not_found, parse, unknown_key, wrong_type, out_of_range, missing_key, invalid };
  ScenarioError(Kind kind, std::string file, std::string key, const std::string& detail);
  Kind kind() const { return kind_; }
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  Kind kind_;
  std::string file_;
  std::string key_;
};

const char* to_string(ScenarioError::Kind k);

struct WheelFaultEvent {
  int wheel = 0;
  double time_s = 0.0;
  WheelFailure failure = WheelFailure::none;
  int entry = 0;  //!< index of the [[faults.wheel]] entry it came from (one event per wheel of the entry)
};

struct WheelBiasEvent {
  int wheel = 0;
  double time_s = 0.0;
  double bias_Nm = 0.0;
  int entry = 0;  //!< index of the [[faults.wheel_bias]] entry it came from
};

/// One key the loader read (Scenario::keys_read).
struct KeyRead {
  bool given = false;  //!< the file has the key (false: the loader's default was applied)
  bool list = false;   //!< an array of tables [[key]]: its entries' keys are "key[i].name"
};

/// The keys whose values the loader converts to the models' units (deg -> rad, deg/h -> rad/s, ppm -> -), as
/// the file gave them or as their default, in the key's own unit: what --echo reports. The model's value is
/// exactly this times the key's factor (scenario_echo.cpp checks it).
struct KeyUnits {
  Vec3 st_attitude_noise_deg = Vec3(0.002, 0.002, 0.02);  //!< [deg] sensors.star_tracker.attitude_noise_deg
  Vec3 st_rate_noise_deg_s = Vec3(0.03, 0.03, 0.3);       //!< [deg/s] ...rate_noise_deg_s
  Vec3 st_misalignment_deg = Vec3::Zero();                //!< [deg] ...misalignment_deg
  double st_sun_exclusion_half_angle_deg = 0.0;           //!< [deg] ...sun_exclusion_half_angle_deg
  double gyro_arw_deg_rt_h = 0.0;                         //!< [deg/rt(h)] sensors.gyro.arw_deg_rt_h
  double gyro_bias_instability_deg_h = 0.0;               //!< [deg/h] ...bias_instability_deg_h
  double gyro_rrw_deg_h_rt_h = 0.0;                       //!< [deg/h/rt(h)] ...rrw_deg_h_rt_h
  Vec3 gyro_bias_deg_h = Vec3::Zero();                    //!< [deg/h] ...bias_deg_h
  Vec3 gyro_scale_factor_ppm = Vec3::Zero();              //!< [ppm] ...scale_factor_ppm
  double orbit_inclination_deg = 98.0;                    //!< [deg] environment.orbit.inclination_deg
  double orbit_raan_deg = 0.0;                            //!< [deg] ...raan_deg
  double orbit_arg_lat0_deg = 0.0;                        //!< [deg] ...arg_lat0_deg
  double magnetic_tilt_deg = 0.0;                         //!< [deg] environment.magnetic.tilt_deg
  std::vector<double> profile_phase_deg;                  //!< [deg] environment.profile[i].phase_deg
  Vec3 w0_BN_B_deg_s = Vec3::Zero();                      //!< [deg/s] initial.w_BN_B_deg_s
};


struct Scenario {
  std::string file;         //!< path it was loaded from ("" for programmatic scenarios)
  std::string name;
  std::string description;
  std::string source;                  //!< [meta] source: the scenario a resolved copy was made from ("" = itself)
  std::vector<std::string> overrides;  //!< [meta] overrides: the "KEY=VALUE" applied to it (adcs run --set)

  // [simulation]
  double duration_s = 10.0;     //!< [s]
  double fsw_period_s = 0.01;   //!< [s]
  double sim_dt_s = 0.001;      //!< [s] RK4 step, divides fsw_period_s
  std::uint64_t seed = 1;

  // [spacecraft]
  std::string spacecraft;
  double mass_kg = 0.0;
  Mat3 inertia_nominal = Mat3::Identity();  //!< [kg m^2] nominal: the FSW's model unless [fsw.model] says otherwise

  // plant truth (spacecraft inertia, or faults.true_inertia_kg_m2), wheels, environment
  PlantParams plant;

  // [sensors]
  StarTrackerParams star_tracker;
  TachometerParams tachometer;
  GyroParams gyro;

  // [initial]
  Quat q0_BN = quat_identity();
  Vec3 w0_BN_B = Vec3::Zero();  //!< [rad/s]

  // [faults]
  bool allow_nonphysical_inertia = false;  //!< faults.allow_nonphysical_inertia (the true inertia's check)
  std::vector<WheelFaultEvent> wheel_faults;
  std::vector<WheelBiasEvent> wheel_biases;

  // [openloop]
  std::string torque_csv;  //!< resolved path ("" when absent)

  /// The converted keys in their own units (what the file said), see KeyUnits.
  KeyUnits key_units;
  /// Every key load_scenario read, dotted ("simulation.seed", "actuators.wheel[1].axis_B", "fsw.kd"), with
  /// whether the file gave it; empty for a programmatic scenario. echo_json (sim/scenario_echo.hpp) reports the
  /// ones that took the loader's default.
  std::map<std::string, KeyRead> keys_read;


  /// The FSW parameter table the scenario resolves to (sim/fsw_table.hpp): the UYS-1 default image with
  /// dt_s, the FSW's model of the spacecraft and the [fsw] keys; each element knows the key it came from.
  /// Empty for an open-loop scenario ([openloop] without [fsw]): no flight software runs there.
  std::optional<FswTable> fsw_table;

  /// Number of FSW steps in the run and sim sub-steps per FSW step.
  std::int64_t fsw_steps() const;
  int substeps() const;
};

/// Largest scenario file read (bytes): a scenario is a few KiB; anything larger (or a device linked as one) is
/// refused before it can exhaust memory.
constexpr std::size_t kMaxScenarioBytes = 1024 * 1024;

/// Largest run without --allow-long-run (FSW steps): 10,000 s at 100 Hz. A longer run is refused up front,
/// since its log grows by about 0.5 KiB a step.
constexpr std::int64_t kMaxRunSteps = 1000000;

/// The text of a scenario file: a regular file of at most kMaxScenarioBytes, read with that bound. Throws
/// ScenarioError (file not found, not a regular file, too large).
std::string read_scenario_text(const std::string& path);

/// Load and validate a scenario file (read_scenario_text, then parse_scenario). Throws ScenarioError.
Scenario load_scenario(const std::string& path);

/// Parse scenario text; `file` is used in messages and to resolve relative paths.
Scenario parse_scenario(const std::string& text, const std::string& file);

/// Parallel-axis shift: inertia about a point displaced by d (from the centre of mass) of a body of mass m.
Mat3 parallel_axis(const Mat3& J_cm, double mass, const Vec3& d);

}  // namespace adcs::sim
