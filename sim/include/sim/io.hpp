// Open-loop torque tables and truth CSV output.
#pragma once

#include "sim/math.hpp"

#include <array>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace adcs::sim {

class CsvError : public std::runtime_error {
 public:
  CsvError(std::string file, int line, const std::string& detail);
  const std::string& file() const { return file_; }
  int line() const { return line_; }  //!< 1-based line number (0: whole file)

 private:
  std::string file_;
  int line_;
};

/// Torque table: rows (t, tau_0 .. tau_{n-1}), zero-order hold between rows, zero before the first row.
/// Format: an optional header line starting with a letter, then numeric rows, comma separated; blank lines
/// and lines starting with '#' are ignored; times finite, >= 0, strictly increasing; torques finite.
class TorqueTable {
 public:
  struct Row {
    double t = 0.0;
    std::array<double, kMaxWheels> torque{};
  };
  static TorqueTable load(const std::string& path, int n_wheels);
  static TorqueTable parse(std::istream& in, const std::string& name, int n_wheels);

  /// Torques held at time t (last row with row.t <= t + 1e-9 * max(1, |t|)).
  std::array<double, kMaxWheels> at(double t) const;
  const std::vector<Row>& rows() const { return rows_; }
  int n_wheels() const { return n_; }

 private:
  std::vector<Row> rows_;
  int n_ = 0;
};

}  // namespace adcs::sim
