// Private to the scenario loader: a typed view of one TOML table that records the keys read, so that a key
// nobody read is reported as unknown, and every failure is a ScenarioError naming the file, the dotted key
// and the TOML line. With a KeyLog every view also writes down each key it read, dotted, with whether the file
// gave it (Scenario::keys_read: what --echo reports as defaults, and what its test checks the echo against). Used by scenario.cpp (plant, sensors, environment, faults, initial state) and
// fsw_table.cpp ([fsw], [fsw.model]).
#pragma once

#include "sim/math.hpp"
#include "sim/scenario.hpp"

#include <toml++/toml.h>

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace adcs::sim::detail {

using Kind = ScenarioError::Kind;

/// Closed interval [lo, hi], or (lo, hi] with lo_open; finite values only.
struct Range {
  double lo;
  double hi;
  bool lo_open = false;
  static Range closed(double a, double b) { return Range{a, b, false}; }
  static Range positive(double b) { return Range{0.0, b, true}; }
  bool contains(double v) const;
  std::string str() const;
};

/// " (line N)" for a node with a source position, "" otherwise.
std::string line_of(const toml::node* n);

/// Every key a loader read: dotted key -> whether the file gave it, and whether it is an array of tables.
using KeyLog = std::map<std::string, KeyRead>;  // KeyRead: sim/scenario.hpp

/// A view of one TOML table (possibly absent) at a dotted path of a scenario file.
class Table {
 public:
  /// log: where the keys read are written down (nullptr: nowhere); the views sub() and tables() make share it.
  Table(const toml::table* t, std::string path, const std::string* file, KeyLog* log = nullptr)
      : t_(t), path_(std::move(path)), file_(file), log_(log) {}

  bool present() const { return t_ != nullptr; }
  bool has(const std::string& k) const { return t_ != nullptr && t_->contains(k); }
  /// Dotted key of k in this table ("fsw.kd", "actuators.wheel[1].axis_B").
  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return *file_; }
  /// The underlying table (nullptr when absent), for readers that walk every key.
  const toml::table* raw() const { return t_; }

  [[noreturn]] void fail(Kind kind, const std::string& k, const std::string& detail, const toml::node* n) const;

  /// The node of key k (nullptr when absent), marking k as read (and logging it as a value key).
  const toml::node* take(const std::string& k);

  double to_number(const toml::node* n, const std::string& k, Range r) const;
  double number(const std::string& k, double def, Range r);
  double number_req(const std::string& k, Range r);
  std::int64_t integer(const std::string& k, std::int64_t def, std::int64_t lo, std::int64_t hi);
  bool boolean(const std::string& k, bool def);
  std::string string(const std::string& k, const std::string& def, const std::vector<std::string>& allowed = {});
  /// An array of count numbers (any length when count is 0), each in r.
  std::vector<double> numbers(const toml::node* n, const std::string& k, std::size_t count, Range r) const;
  Vec3 vec3(const std::string& k, const Vec3& def, Range r);
  /// A non-zero direction, normalised.
  Vec3 unit3(const std::string& k, const Vec3& def);
  /// A unit quaternion (within 1e-6), normalised.
  Quat quat(const std::string& k, const Quat& def);
  /// 3x3 nested array, or 3 numbers for a diagonal matrix; must be a physical inertia: symmetric, positive
  /// definite and (check_triangle) satisfying the triangle inequality of the principal moments.
  Mat3 inertia(const std::string& k, const Mat3& def, bool required, bool check_triangle = true);
  /// Sub-table k (an absent view when k is absent).
  Table sub(const std::string& k);
  /// Array of tables [[k]], each viewed as "k[i]" (k is logged as a list; the keys of its entries as "k[i].key").
  std::vector<Table> tables(const std::string& k);
  /// Required non-empty array of integers, each in [lo, hi].
  std::vector<std::int64_t> integers(const std::string& k, std::int64_t lo, std::int64_t hi);

  /// Every key of the table must have been read (else: unknown key).
  void finish() const;

 private:
  /// Mark k as read; log it when log_as is not none. Returns its node (nullptr when absent).
  enum class LogAs { none, value, list };
  const toml::node* mark(const std::string& k, LogAs log_as);

  const toml::table* t_;
  std::string path_;
  const std::string* file_;
  KeyLog* log_;
  std::set<std::string> used_;
};

/// value must be a positive integer multiple of base (or zero when allow_zero).
void check_multiple(Table& t, const std::string& k, double value, double base, bool allow_zero);

}  // namespace adcs::sim::detail
