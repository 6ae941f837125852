// The FSW parameter table a scenario resolves to (docs/sim.md, "The FSW table"): the variant-independent
// table image of fsw/inc/adcs/adcs_table_image.h, with the scenario key every element came from.
//
// Resolution (load_scenario does it; sim/src/fsw_table.cpp): the UYS-1 default image, dt_s from
// simulation.fsw_period_s, the FSW's model of the spacecraft from [spacecraft] / [[actuators.wheel]] or
// [fsw.model], then the [fsw] keys as the registry (fsw/inc/adcs/adcs_table_fields.h) describes them, then
// the range check of every element and the rules that need the file and key in their message.
#pragma once

#include "adcs/adcs_table_image.h"

#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace adcs::sim {

/// Where one element of the table came from.
struct FswOrigin {
  /// Dotted scenario key that set it ("fsw.kd", "spacecraft.inertia_kg_m2", "actuators.wheel[1].axis_B",
  /// "fsw.model.wheel[0].torque_max_Nm", "simulation.fsw_period_s"); "" = the UYS-1 default image.
  std::string key;
  /// The number as the scenario gave it, before the key's conversion (deg, s, 1-sigma); NaN when the key's
  /// value is not a number (a name, a boolean) or the element is derived (a normalised axis, an index).
  double value = std::numeric_limits<double>::quiet_NaN();
};

/// An [fsw] key as the scenario gave it (FswTable::fsw_keys), before the key's conversion.
struct FswKeyValue {
  int field = -1;               //!< the field it set (the controller shorthand sets ua_law too)
  std::vector<double> numbers;  //!< its numbers in the key's unit: one, or one per element of the field (a
                                //!< broadcast number or [diagonal, off-diagonal] expanded); empty otherwise
  std::string name;             //!< a value name as written ("pd", "hybrid"); "" otherwise
  std::optional<bool> flag;     //!< a flag's value; empty otherwise
};

class FswTable {
 public:
  /// The UYS-1 default image (adcs_cfg_uys1_image), every element from the default.
  FswTable();

  const adcs_table_image_t& image() const { return image_; }
  /// Element e of field f (adcs_table_field_id_t) as a double.
  double get(int field, int element = 0) const;
  const FswOrigin& origin(int field, int element = 0) const;
  /// True when every element of field f is the default image's.
  bool is_default(int field) const;
  /// The scenario keys that set at least one element, each once, in registry order.
  std::vector<std::string> keys() const;
  /// Every [fsw] key the scenario gave ("fsw.kd"), with its value as written (the resolver notes them).
  const std::map<std::string, FswKeyValue>& fsw_keys() const { return fsw_keys_; }
  void note_fsw_key(const std::string& key, FswKeyValue value) { fsw_keys_[key] = std::move(value); }

  /// Set element e of field f to a stored value (integer kinds: v integral and in range; no check here).
  void set(int field, int element, double stored, FswOrigin origin);

  /// adcs_table_image_crc of the image.
  std::uint32_t crc() const;
  /// The image as TOML (adcs_table_write_toml), identified by version and crc(). 0, or -1 on a write error.
  int write_toml(std::FILE* f, std::int32_t version = 0) const;
  std::string toml(std::int32_t version = 0) const;

 private:
  adcs_table_image_t image_;
  std::vector<std::vector<FswOrigin>> origin_;  // [field][element]
  std::map<std::string, FswKeyValue> fsw_keys_;
};

/// Field id of a table field name (adcs_table_find_name); throws std::invalid_argument when unknown.
int fsw_field(const char* name);

}  // namespace adcs::sim
