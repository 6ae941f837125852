// The echo of a loaded scenario (adcs_sim_node --echo FILE, docs/sim.md "Echo of the applied values"): every
// value the loader applied, in the scenario's own key space and units, after its normalisation (unit axes and
// quaternions, the resolved path of openloop.torque_csv), so that a campaign can check that each value it
// asked for is the value the run used, bit for bit.
#pragma once

#include "sim/scenario.hpp"

#include <string>

namespace adcs::sim {

/// The JSON document of sc (a function of the loaded Scenario: nothing is read again):
///   {"scenario": FILE,
///    "keys": {"simulation.duration_s": 300, ..., "actuators.wheel[0].axis_B": [..], ...,
///             "faults.wheel": [{"wheels": [2], "mode": "stuck", "time_s": 10}], ..., "fsw.kd": 2.5},
///    "defaults": [the keys read that took the loader's default, including "list[i].key" keys of list entries],
///    "fsw_table": {every table field: its value in the stored unit, as fsw_table.toml writes it} | null,
///    "fsw_table_defaults": [the fields left at the UYS-1 default image]}
/// Numbers are written with %.17g (they read back as the same double); integers as integers.
/// Throws std::logic_error when a converted key's value (Scenario::key_units) does not give the model's value
/// (a Scenario changed after loading without its key_units).
std::string echo_json(const Scenario& sc);

}  // namespace adcs::sim
