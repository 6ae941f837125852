// Resolution of a scenario into the FSW parameter table (sim/fsw_table.hpp, docs/sim.md "The FSW table").
// The [fsw] keys, their value types and conversions are the registry's (adcs_table_fields.h through
// adcs_table_meta): this file holds no list of keys, only the shorthands kept for existing scenarios and the
// keys that moved to the spacecraft model.
#include "fsw_table_resolve.hpp"

#include "adcs_table_meta.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <stdexcept>
#include <utility>

namespace adcs::sim {

namespace {

constexpr int kFields = static_cast<int>(ADCS_TABLE_N_FIELDS);

const adcs_table_field_info_t& info(int f) { return adcs_table_field_info[f]; }
const adcs_table_meta_t& meta(int f) { return adcs_table_meta[f]; }
int count_of(int f) { return static_cast<int>(info(f).count); }

bool integer_kind(int f) {
  const int k = info(f).kind;
  return k == ADCS_TK_INT || k == ADCS_TK_BOOL || k == ADCS_TK_ENUM || k == ADCS_TK_TIME;
}

void check_index(int f, int e) {
  if (f < 0 || f >= kFields || e < 0 || e >= count_of(f)) {
    throw std::out_of_range("FSW table: no element " + std::to_string(e) + " of field " + std::to_string(f));
  }
}

}  // namespace

FswTable::FswTable() : image_(), origin_(static_cast<std::size_t>(kFields)) {
  adcs_cfg_uys1_image(&image_);
  for (int f = 0; f < kFields; ++f) {
    origin_[static_cast<std::size_t>(f)].resize(static_cast<std::size_t>(count_of(f)));
  }
}

double FswTable::get(int field, int element) const {
  check_index(field, element);
  return adcs_table_get(&image_, field, element);
}

const FswOrigin& FswTable::origin(int field, int element) const {
  check_index(field, element);
  return origin_[static_cast<std::size_t>(field)][static_cast<std::size_t>(element)];
}

bool FswTable::is_default(int field) const {
  check_index(field, 0);
  const auto& o = origin_[static_cast<std::size_t>(field)];
  return std::all_of(o.begin(), o.end(), [](const FswOrigin& x) { return x.key.empty(); });
}

std::vector<std::string> FswTable::keys() const {
  std::vector<std::string> out;
  for (const auto& field : origin_) {
    for (const FswOrigin& o : field) {
      if (!o.key.empty() && std::find(out.begin(), out.end(), o.key) == out.end()) {
        out.push_back(o.key);
      }
    }
  }
  return out;
}

void FswTable::set(int field, int element, double stored, FswOrigin origin) {
  check_index(field, element);
  adcs_table_set(&image_, field, element, stored);
  origin_[static_cast<std::size_t>(field)][static_cast<std::size_t>(element)] = std::move(origin);
}

std::uint32_t FswTable::crc() const { return adcs_table_image_crc(&image_); }

int FswTable::write_toml(std::FILE* f, std::int32_t version) const {
  const adcs_table_id_t id{version, crc()};
  return adcs_table_write_toml(f, &image_, &id);
}

std::string FswTable::toml(std::int32_t version) const {
  char* buf = nullptr;
  std::size_t size = 0;
  std::FILE* f = open_memstream(&buf, &size);
  if (f == nullptr) {
    throw std::runtime_error("FSW table: open_memstream failed");
  }
  const int rc = write_toml(f, version);
  std::fclose(f);
  std::string out(buf, size);
  std::free(buf);
  if (rc != 0) {
    throw std::runtime_error("FSW table: TOML write failed");
  }
  return out;
}

int fsw_field(const char* name) {
  const int f = adcs_table_find_name(name);
  if (f < 0) {
    throw std::invalid_argument(std::string("no FSW table field ") + (name != nullptr ? name : "(null)"));
  }
  return f;
}

namespace detail {

namespace {

constexpr double kParallelMin = 0.01;   // |a_i x a_j| of two wheel axes of the FSW's model
constexpr double kSpanPivotMin = 1e-3;  // smallest Cholesky pivot of sum a a^T of the enabled wheels
constexpr double kQuatUnitTol = 1e-6;   // |q_ref| - 1

/// Keys that set the spacecraft model before it became the FSW's model of [spacecraft] / [[actuators.wheel]].
struct MovedKey {
  const char* key;
  const char* now;
};
constexpr MovedKey kMovedKeys[] = {
    {"J_diag",
     "the FSW's inertia is spacecraft.inertia_kg_m2 (inertia_kg_m2 in [fsw.model] for a deliberate model mismatch)"},
    {"torque_max_Nm",
     "the FSW's wheel torque limits are torque_max_Nm of each [[actuators.wheel]] (of each [[fsw.model.wheel]] for a "
     "deliberate model mismatch)"},
    {"h_max_Nms",
     "the FSW's wheel momentum limits are momentum_max_Nms of each [[actuators.wheel]] (of each [[fsw.model.wheel]] "
     "for a deliberate model mismatch)"},
};

/// Other names of a registry key, kept for existing scenarios.
struct Alias {
  const char* key;
  const char* registry_key;
};
constexpr Alias kAliases[] = {{"ki", "robust_pid_ki"}};

/// Shortest text that reads back as v.
std::string fmt(double v) {
  char buf[40];
  for (int prec = 6; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) {
      break;
    }
  }
  return buf;
}

std::string fmt_vec(const Vec3& v) { return "(" + fmt(v(0)) + ", " + fmt(v(1)) + ", " + fmt(v(2)) + ")"; }

/// A stored value as the table writes it: the name of an enum or bool value, else the number.
std::string fmt_stored(int f, double v) {
  const int kind = adcs_table_field_info[f].kind;
  if (kind == ADCS_TK_ENUM || kind == ADCS_TK_BOOL) {
    char name[64];
    adcs_table_enum_name(f, static_cast<int32_t>(v), name, sizeof name);
    if (name[0] != '\0') {
      return name;
    }
  }
  return fmt(v);
}

bool as_number(const toml::node& n, double& v) {
  if (const auto* f = n.as_floating_point()) {
    v = f->get();
    return true;
  }
  if (const auto* i = n.as_integer()) {
    v = static_cast<double>(i->get());
    return true;
  }
  return false;
}

/// The FSW's model of the spacecraft, each value with the key it came from.
struct Model {
  Mat3 J = Mat3::Identity();
  std::string J_key;
  int n = 0;
  std::string n_key;  // the wheel list: "actuators.wheel" or "fsw.model.wheel"
  std::array<Vec3, kMaxWheels> axis{};
  std::array<double, kMaxWheels> tmax{};
  std::array<double, kMaxWheels> hmax{};
  std::array<std::string, kMaxWheels> axis_key;
  std::array<std::string, kMaxWheels> tmax_key;
  std::array<std::string, kMaxWheels> hmax_key;
};

struct Deferred {
  int field;
  int element;
  double value;
  FswOrigin origin;
};

class Resolver {
 public:
  Resolver(Table& top, const Scenario& sc) : top_(top), sc_(sc) {}

  FswTable run() {
    t_.set(ADCS_TF_ID_dt_s, 0, sc_.fsw_period_s, FswOrigin{"simulation.fsw_period_s", sc_.fsw_period_s});
    Table fsw = top_.sub("fsw");
    model_from_plant();
    {
      Table mt = fsw.sub("model");
      model_overrides(mt);
      mt.finish();
    }
    check_model();
    write_model();
    apply_keys(fsw);
    fsw.finish();
    for (const Deferred& d : steps_) {  // s -> FSW steps once every other key is in
      put(d.field, d.element, std::round(d.value / t_.get(ADCS_TF_ID_dt_s)), d.origin);
    }
    check_table();
    return t_;
  }

 private:
  // ---- messages ----------------------------------------------------------------------------------------

  const toml::node* node_at(const std::string& key) const {
    return (key.empty() || top_.raw() == nullptr) ? nullptr : top_.raw()->at_path(key).node();
  }

  [[noreturn]] void refuse(Kind kind, const std::string& key, const std::string& detail) const {
    throw ScenarioError(kind, top_.file(), key, detail + line_of(node_at(key)));
  }

  /// The bound of a converted [fsw] key in the key's own unit, e.g. "; the key's bound: [5.7e-05, 573]".
  std::string key_bound(int f, const FswOrigin& o) const {
    const adcs_table_meta_t& m = meta(f);
    if (o.key.rfind("fsw.", 0) != 0 || o.key.rfind("fsw.model.", 0) == 0 || m.scale <= 0.0) {
      return "";
    }
    double lo = info(f).lo;
    double hi = info(f).hi;
    if (m.xform == ADCS_TX_SCALE) {
      lo /= m.scale;
      hi /= m.scale;
    } else if (m.xform == ADCS_TX_SQUARE && lo >= 0.0) {
      lo = std::sqrt(lo) / m.scale;
      hi = std::sqrt(hi) / m.scale;
    } else if (m.xform == ADCS_TX_STEPS) {
      lo *= t_.get(ADCS_TF_ID_dt_s);
      hi *= t_.get(ADCS_TF_ID_dt_s);
    } else {
      return "";
    }
    char buf[96];
    std::snprintf(buf, sizeof buf, "; bound of %s: %s%.9g, %.9g]", o.key.c_str(),
                  ((info(f).flags & ADCS_TF_LO_OPEN) != 0U) ? "(" : "[", lo, hi);
    return buf;
  }

  /// A refusal of the table (adcs_table_diag_t) as the key the user wrote, its value and the bound.
  [[noreturn]] void refuse_diag(const adcs_table_diag_t& d, const FswOrigin& o) const {
    char buf[320];
    adcs_table_diag_format(&d, buf, sizeof buf);
    std::string detail;
    if (!std::isnan(o.value) && o.value != d.value) {
      detail = "value " + fmt(o.value) + " -> ";
    }
    detail += buf;
    if (d.rule == ADCS_TABLE_RULE_BOUND) {
      detail += key_bound(d.field, o);
    }
    const bool range = d.rule == ADCS_TABLE_RULE_BOUND || d.rule == ADCS_TABLE_RULE_NONFINITE ||
                       d.rule == ADCS_TABLE_RULE_NOT_INTEGER;
    const std::string key = o.key.empty() ? std::string("table.") + meta(d.field).name : o.key;
    refuse(range ? Kind::out_of_range : Kind::invalid, key, detail);
  }

  // ---- storing ------------------------------------------------------------------------------------------

  /// Store one element; an integer element is checked against its bounds first (it could not be stored).
  void store(int f, int e, double stored, const FswOrigin& o) {
    if (integer_kind(f)) {
      const adcs_table_field_info_t& fi = info(f);
      const bool lo_ok = ((fi.flags & ADCS_TF_LO_OPEN) != 0U) ? stored > fi.lo : stored >= fi.lo;
      int32_t rule = ADCS_TABLE_RULE_NONE;
      if (!std::isfinite(stored)) {
        rule = ADCS_TABLE_RULE_NONFINITE;
      } else if (!lo_ok || stored > fi.hi) {
        rule = (fi.kind == ADCS_TK_BOOL || fi.kind == ADCS_TK_ENUM) ? ADCS_TABLE_RULE_NOT_INTEGER : ADCS_TABLE_RULE_BOUND;
      }
      if (rule != ADCS_TABLE_RULE_NONE) {
        refuse_diag(adcs_table_diag_t{f, e, rule, stored}, o);
      }
    }
    t_.set(f, e, stored, o);
  }

  /// Store an element set by an [fsw] key; two keys that set the same field to different values conflict.
  void put(int f, int e, double stored, const FswOrigin& o) {
    const auto it = set_by_.find(f);
    if (it != set_by_.end() && it->second != o.key && t_.get(f, e) != stored) {
      refuse(Kind::invalid, o.key,
             "conflicts with " + it->second + ": both set " + meta(f).name + " (" + fmt_stored(f, t_.get(f, e)) +
                 " and " + fmt_stored(f, stored) + ")");
    }
    store(f, e, stored, o);
    set_by_[f] = o.key;
  }

  // ---- the FSW's model of the spacecraft ------------------------------------------------------------------

  void model_from_plant() {
    m_.J = sc_.inertia_nominal;
    m_.J_key = "spacecraft.inertia_kg_m2";
    m_.n = sc_.plant.n_wheels;
    m_.n_key = "actuators.wheel";
    for (std::size_t i = 0; i < static_cast<std::size_t>(m_.n); ++i) {
      const WheelParams& w = sc_.plant.wheels[i];
      const std::string base = "actuators.wheel[" + std::to_string(i) + "].";
      m_.axis[i] = w.axis_B;
      m_.tmax[i] = w.torque_max;
      m_.hmax[i] = w.momentum_max;
      m_.axis_key[i] = base + "axis_B";
      m_.tmax_key[i] = base + "torque_max_Nm";
      m_.hmax_key[i] = base + "momentum_max_Nms";
    }
  }

  /// A number of [[fsw.model.wheel]], or the same-index [[actuators.wheel]] value when there is one.
  void model_number(Table& w, const std::string& k, std::size_t i, double plant, double& v, std::string& key) {
    const toml::node* n = w.take(k);
    if (n != nullptr) {
      if (!as_number(*n, v)) {
        w.fail(Kind::wrong_type, k, "expected a number", n);
      }
      key = w.key(k);
    } else if (static_cast<int>(i) < sc_.plant.n_wheels) {
      v = plant;
      key = "actuators.wheel[" + std::to_string(i) + "]." + k;
    } else {
      w.fail(Kind::missing_key, k, "required: there is no [[actuators.wheel]] " + std::to_string(i) + " to take it from",
             nullptr);
    }
  }

  void model_overrides(Table& mt) {
    if (!mt.present()) {
      return;
    }
    if (mt.has("inertia_kg_m2")) {
      m_.J = mt.inertia("inertia_kg_m2", m_.J, true);
      m_.J_key = mt.key("inertia_kg_m2");
    }
    if (!mt.has("wheel")) {
      return;
    }
    std::vector<Table> wheels = mt.tables("wheel");
    if (wheels.size() > static_cast<std::size_t>(kMaxWheels)) {
      mt.fail(Kind::out_of_range, "wheel", std::to_string(wheels.size()) + " wheels: at most 4", nullptr);
    }
    m_.n = static_cast<int>(wheels.size());
    m_.n_key = mt.key("wheel");
    for (std::size_t i = 0; i < wheels.size(); ++i) {
      Table& w = wheels[i];
      if (!w.has("axis_B")) {
        w.fail(Kind::missing_key, "axis_B", "required spin axis", nullptr);
      }
      m_.axis[i] = w.unit3("axis_B", Vec3::Zero());
      m_.axis_key[i] = w.key("axis_B");
      const bool plant = static_cast<int>(i) < sc_.plant.n_wheels;
      model_number(w, "torque_max_Nm", i, plant ? sc_.plant.wheels[i].torque_max : 0.0, m_.tmax[i], m_.tmax_key[i]);
      model_number(w, "momentum_max_Nms", i, plant ? sc_.plant.wheels[i].momentum_max : 0.0, m_.hmax[i],
                   m_.hmax_key[i]);
      w.finish();
    }
  }

  void check_model() const {
    for (std::size_t j = 1; j < static_cast<std::size_t>(m_.n); ++j) {
      for (std::size_t i = 0; i < j; ++i) {
        const double c = m_.axis[i].cross(m_.axis[j]).norm();
        if (c < kParallelMin) {
          refuse(Kind::invalid, m_.axis_key[j],
                 "wheel axis " + fmt_vec(m_.axis[j]) + " parallel or anti-parallel to " + m_.axis_key[i] + " " +
                     fmt_vec(m_.axis[i]) + ": |a_" + std::to_string(i) + " x a_" + std::to_string(j) +
                     "| = " + fmt(c) + ", must be >= " + fmt(kParallelMin));
        }
      }
    }
  }

  void write_model() {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        store(ADCS_TF_ID_J_B, 3 * r + c, m_.J(r, c), FswOrigin{m_.J_key, m_.J(r, c)});
      }
    }
    store(ADCS_TF_ID_n_wheels, 0, m_.n, FswOrigin{m_.n_key, static_cast<double>(m_.n)});
    for (int j = 0; j < kMaxWheels; ++j) {
      const auto u = static_cast<std::size_t>(j);
      const bool installed = j < m_.n;
      for (int c = 0; c < 3; ++c) {
        store(ADCS_TF_ID_wheel_axis_B, 3 * j + c, installed ? m_.axis[u](c) : 0.0,
              FswOrigin{installed ? m_.axis_key[u] : m_.n_key, std::numeric_limits<double>::quiet_NaN()});
      }
      store(ADCS_TF_ID_wheel_enabled, j, installed ? 1.0 : 0.0,
            FswOrigin{m_.n_key, std::numeric_limits<double>::quiet_NaN()});
      if (installed) {  // an unused slot keeps the default image's limits
        store(ADCS_TF_ID_wheel_torque_max_Nm, j, m_.tmax[u], FswOrigin{m_.tmax_key[u], m_.tmax[u]});
        store(ADCS_TF_ID_wheel_h_max_Nms, j, m_.hmax[u], FswOrigin{m_.hmax_key[u], m_.hmax[u]});
      }
    }
  }

  // ---- the [fsw] keys -----------------------------------------------------------------------------------

  /// The numbers a key gives for field f (count of them), in the shapes its conversion accepts.
  std::vector<double> numbers_of(Table& fsw, const std::string& k, const toml::node& n, int f) const {
    const int count = count_of(f);
    const int xform = meta(f).xform;
    double v = 0.0;
    if (count == 1 || (xform == ADCS_TX_BROADCAST && !n.is_array())) {
      if (!as_number(n, v)) {
        fsw.fail(Kind::wrong_type, k,
                 count == 1 ? "expected a number"
                            : "expected a number (for every element) or an array of " + std::to_string(count) +
                                  " numbers",
                 &n);
      }
      return std::vector<double>(static_cast<std::size_t>(count), v);
    }
    const toml::array* a = n.as_array();
    std::vector<double> out;
    bool ok = a != nullptr;
    if (ok && xform == ADCS_TX_SYM2 && a->size() == 2) {  // [diagonal, off-diagonal]
      double d = 0.0;
      double o = 0.0;
      ok = as_number((*a)[0], d) && as_number((*a)[1], o);
      for (int i = 0; ok && i < 9; ++i) {
        out.push_back((i % 4 == 0) ? d : o);
      }
    } else if (ok && xform == ADCS_TX_SYM2 && a->size() == 3) {  // 3x3 array of arrays
      for (const toml::node& row : *a) {
        const toml::array* r = row.as_array();
        ok = ok && r != nullptr && r->size() == 3;
        for (std::size_t c = 0; ok && c < 3; ++c) {
          ok = as_number((*r)[c], v);
          out.push_back(v);
        }
      }
    } else if (ok && static_cast<int>(a->size()) == count) {
      for (const toml::node& e : *a) {
        ok = ok && as_number(e, v);
        out.push_back(v);
      }
    } else {
      ok = false;
    }
    if (!ok) {
      std::string want = "expected an array of " + std::to_string(count) + " numbers";
      if (xform == ADCS_TX_SYM2) {
        want = "expected [diagonal, off-diagonal], 9 numbers row by row or a 3x3 array of arrays";
      } else if (xform == ADCS_TX_BROADCAST) {
        want = "expected a number (for every element) or an array of " + std::to_string(count) + " numbers";
      }
      fsw.fail(Kind::wrong_type, k, want, &n);
    }
    if (xform == ADCS_TX_SYM2) {
      const double scale = std::max(1.0, *std::max_element(out.begin(), out.end(), [](double x, double y) {
        return std::fabs(x) < std::fabs(y);
      }));
      for (int r = 0; r < 3; ++r) {
        for (int c = r + 1; c < 3; ++c) {
          const double x = out[static_cast<std::size_t>(3 * r + c)];
          const double y = out[static_cast<std::size_t>(3 * c + r)];
          if (std::fabs(x - y) > 1e-9 * std::fabs(scale)) {
            fsw.fail(Kind::invalid, k,
                     "not symmetric: element (" + std::to_string(r) + ", " + std::to_string(c) + ") = " + fmt(x) +
                         ", (" + std::to_string(c) + ", " + std::to_string(r) + ") = " + fmt(y),
                     &n);
          }
        }
      }
    }
    return out;
  }

  void apply_enum(Table& fsw, const std::string& k, const toml::node& n, int f) {
    const std::string key = fsw.key(k);
    char list[256];
    adcs_table_enum_list(f, list, sizeof list);
    std::string allowed = list;
    if (f == ADCS_TF_ID_controller) {  // shorthand: a ua_law name = underactuated with that law
      adcs_table_enum_list(ADCS_TF_ID_ua_law, list, sizeof list);
      allowed += std::string(", or a ua_law (") + list + "): underactuated with that law";
    }
    const auto* s = n.as_string();
    if (s == nullptr) {
      fsw.fail(Kind::wrong_type, k, "expected a string: one of {" + allowed + "}", &n);
    }
    const std::string name = s->get();
    const FswOrigin o{key, std::numeric_limits<double>::quiet_NaN()};
    FswKeyValue kv;
    kv.field = f;
    kv.name = name;
    t_.note_fsw_key(key, kv);
    int32_t v = 0;
    if (adcs_table_enum_value(f, name.c_str(), &v) == 0) {
      put(f, 0, v, o);
      return;
    }
    int32_t law = 0;
    int32_t ua = 0;
    if (f == ADCS_TF_ID_controller && adcs_table_enum_value(ADCS_TF_ID_ua_law, name.c_str(), &law) == 0 &&
        adcs_table_enum_value(ADCS_TF_ID_controller, "underactuated", &ua) == 0) {
      put(ADCS_TF_ID_controller, 0, ua, o);
      put(ADCS_TF_ID_ua_law, 0, law, o);
      return;
    }
    fsw.fail(Kind::out_of_range, k, "'" + name + "' is not one of {" + allowed + "}", &n);
  }

  void apply_wheel_off(Table& fsw, const std::string& k, const toml::node& n, int f) {
    const auto* i = n.as_integer();
    if (i == nullptr) {
      fsw.fail(Kind::wrong_type, k, "expected an integer wheel index", &n);
    }
    if (i->get() < 0 || i->get() >= m_.n) {
      fsw.fail(Kind::out_of_range, k,
               "wheel index " + std::to_string(i->get()) + " not in [0, " + std::to_string(m_.n - 1) +
                   "]: the FSW's model has " + std::to_string(m_.n) + " wheels (" + m_.n_key + ")",
               &n);
    }
    disabled_key_ = fsw.key(k);
    FswKeyValue kv;
    kv.field = f;
    kv.numbers = {static_cast<double>(i->get())};
    t_.note_fsw_key(disabled_key_, kv);
    put(f, static_cast<int>(i->get()), 0.0, FswOrigin{disabled_key_, static_cast<double>(i->get())});
  }

  void apply_numbers(Table& fsw, const std::string& k, const toml::node& n, int f) {
    const std::vector<double> vals = numbers_of(fsw, k, n, f);
    FswKeyValue kv;
    kv.field = f;
    kv.numbers = vals;
    t_.note_fsw_key(fsw.key(k), kv);
    const adcs_table_meta_t& m = meta(f);
    const int kind = info(f).kind;
    for (std::size_t e = 0; e < vals.size(); ++e) {
      const double v = vals[e];
      const FswOrigin o{fsw.key(k), v};
      const int el = static_cast<int>(e);
      switch (m.xform) {
        case ADCS_TX_SCALE: {
          const double s = v * m.scale;
          put(f, el, (kind == ADCS_TK_TIME && std::isfinite(s)) ? std::round(s) : s, o);
          break;
        }
        case ADCS_TX_SQUARE: {
          const double s = v * m.scale;
          put(f, el, s * s, o);
          break;
        }
        case ADCS_TX_STEPS:
          steps_.push_back(Deferred{f, el, v, o});
          break;
        default:  // NONE, SYM2, BROADCAST: the numbers as they are
          if ((kind == ADCS_TK_INT || kind == ADCS_TK_TIME) && std::isfinite(v) && v != std::floor(v)) {
            fsw.fail(Kind::wrong_type, k, "expected an integer, got " + fmt(v), &n);
          }
          put(f, el, v, o);
          break;
      }
    }
  }

  void apply_key(Table& fsw, const std::string& k, const toml::node& n) {
    for (const MovedKey& mk : kMovedKeys) {
      if (k == mk.key) {
        fsw.fail(Kind::unknown_key, k, std::string("no longer an [fsw] key: ") + mk.now, &n);
      }
    }
    std::string registry_key = k;
    for (const Alias& a : kAliases) {
      if (k == a.key) {
        registry_key = a.registry_key;
      }
    }
    const int f = adcs_table_find_key(registry_key.c_str());
    if (f < 0) {
      fsw.fail(Kind::unknown_key, k, "not an [fsw] key (the keys of the FSW table: docs/table-reference.md)", &n);
    }
    const int kind = info(f).kind;
    if (meta(f).xform == ADCS_TX_WHEEL_OFF) {
      apply_wheel_off(fsw, k, n, f);
    } else if (kind == ADCS_TK_ENUM) {
      apply_enum(fsw, k, n, f);
    } else if (kind == ADCS_TK_BOOL) {
      const auto* b = n.as_boolean();
      if (b == nullptr || count_of(f) != 1) {
        fsw.fail(Kind::wrong_type, k, "expected a boolean (true or false)", &n);
      }
      FswKeyValue kv;
      kv.field = f;
      kv.flag = b->get();
      t_.note_fsw_key(fsw.key(k), kv);
      put(f, 0, b->get() ? 1.0 : 0.0, FswOrigin{fsw.key(k), b->get() ? 1.0 : 0.0});
    } else {
      apply_numbers(fsw, k, n, f);
    }
  }

  void apply_keys(Table& fsw) {
    if (!fsw.present()) {
      return;
    }
    std::vector<std::pair<std::string, const toml::node*>> keys;
    for (const auto& kv : *fsw.raw()) {
      const std::string k(kv.first.str());
      if (k != "model") {
        keys.emplace_back(k, &kv.second);
      }
    }
    // In file order (the result does not depend on it: conflicting keys are refused, STEPS come last).
    std::stable_sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
      return a.second->source().begin.line < b.second->source().begin.line;
    });
    for (const auto& [k, n] : keys) {
      (void)fsw.take(k);
      apply_key(fsw, k, *n);
    }
  }

  // ---- the checks ---------------------------------------------------------------------------------------

  void check_table() const {
    adcs_table_diag_t d{};
    if (adcs_table_image_check(&t_.image(), &d) != ADCS_OK) {
      refuse_diag(d, t_.origin(d.field, std::max(0, d.element)));
    }
    double qn = 0.0;
    for (int i = 0; i < 4; ++i) {
      qn += t_.get(ADCS_TF_ID_q_ref, i) * t_.get(ADCS_TF_ID_q_ref, i);
    }
    qn = std::sqrt(qn);
    if (std::fabs(qn - 1.0) > kQuatUnitTol) {
      refuse(Kind::out_of_range, t_.origin(ADCS_TF_ID_q_ref).key,
             "quaternion norm " + fmt(qn) + " differs from 1 by more than " + fmt(kQuatUnitTol));
    }
    check_wheels();
    if (t_.get(ADCS_TF_ID_gyro) != 0.0 && !sc_.gyro.enabled) {
      // The FSW waits for ADCS_GYRO every step when told a gyro is installed: the sim must publish one.
      refuse(Kind::invalid, t_.origin(ADCS_TF_ID_gyro).key,
             "fsw.gyro = true needs a gyro: set sensors.gyro.enabled = true");
    }
  }

  void check_wheels() const {
    const std::string& which = disabled_key_.empty() ? m_.n_key : disabled_key_;
    Mat3 M = Mat3::Zero();
    int enabled = 0;
    for (int j = 0; j < m_.n; ++j) {
      if (t_.get(ADCS_TF_ID_wheel_enabled, j) != 0.0) {
        const Vec3& a = m_.axis[static_cast<std::size_t>(j)];
        M += a * a.transpose();
        ++enabled;
      }
    }
    if (enabled == 0) {
      refuse(Kind::invalid, which, "no wheel enabled in the FSW's model (" + m_.n_key + ")");
    }
    int32_t ua = 0;
    (void)adcs_table_enum_value(ADCS_TF_ID_controller, "underactuated", &ua);
    const auto ctrl = static_cast<int32_t>(t_.get(ADCS_TF_ID_controller));
    if (ctrl != ua) {  // 3-axis pointing: the enabled wheels must span 3 axes
      const double pivot = smallest_pivot(M);
      if (pivot < kSpanPivotMin) {
        char name[64];
        adcs_table_enum_name(ADCS_TF_ID_controller, ctrl, name, sizeof name);
        refuse(Kind::invalid, which,
               std::string("controller ") + name + " needs the enabled wheels to span 3 axes: " +
                   std::to_string(enabled) + " enabled, smallest Cholesky pivot of sum a a^T = " + fmt(pivot) +
                   ", must be >= " + fmt(kSpanPivotMin));
      }
    }
    const double h_meas = t_.get(ADCS_TF_ID_h_meas_max_Nms);
    const FswOrigin& ho = t_.origin(ADCS_TF_ID_h_meas_max_Nms);
    for (int j = 0; j < m_.n; ++j) {
      const auto u = static_cast<std::size_t>(j);
      if (m_.hmax[u] > h_meas) {
        refuse(Kind::invalid, ho.key.empty() ? m_.hmax_key[u] : ho.key,
               "wheel momentum limit " + fmt(m_.hmax[u]) + " N m s (" + m_.hmax_key[u] +
                   ") above h_meas_max_Nms = " + fmt(h_meas) +
                   " N m s, the FSW's plausibility limit of a tachometer momentum: raise fsw.h_meas_max_Nms");
      }
    }
  }

  /// Smallest pivot of the Cholesky (LDL^T) factorisation of a symmetric 3x3, in natural order.
  static double smallest_pivot(const Mat3& M) {
    Mat3 A = M;
    double smallest = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      const double d = A(k, k);
      smallest = std::min(smallest, d);
      if (!(d > 0.0)) {
        break;
      }
      for (int i = k + 1; i < 3; ++i) {
        for (int j = k + 1; j < 3; ++j) {
          A(i, j) -= A(i, k) * A(k, j) / d;
        }
      }
    }
    return smallest;
  }

  Table& top_;
  const Scenario& sc_;
  FswTable t_;
  Model m_;
  std::vector<Deferred> steps_;
  std::map<int, std::string> set_by_;  // field -> the [fsw] key that set it
  std::string disabled_key_;           // "fsw.wheel_disabled" when given
};

}  // namespace

FswTable resolve_fsw_table(Table& top, const Scenario& sc) {
  return Resolver(top, sc).run();
}

}  // namespace detail

}  // namespace adcs::sim
