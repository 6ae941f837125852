// Private to the scenario loader: resolution of a scenario into the FSW parameter table (sim/fsw_table.hpp).
#pragma once

#include "scenario_toml.hpp"
#include "sim/fsw_table.hpp"
#include "sim/scenario.hpp"

namespace adcs::sim::detail {

/// Resolve the scenario's FSW table: the UYS-1 default image, dt_s = sc.fsw_period_s, the FSW's model of the
/// spacecraft (sc's nominal inertia and wheels, or [fsw.model]), the [fsw] keys by the registry, then the
/// checks. `top` is the scenario's root view: [fsw] is read (and every key of it accounted for) through it.
/// Throws ScenarioError naming the file, the dotted key, the value and the bound.
FswTable resolve_fsw_table(Table& top, const Scenario& sc);

}  // namespace adcs::sim::detail
