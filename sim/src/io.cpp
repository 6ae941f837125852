#include "sim/io.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace adcs::sim {

CsvError::CsvError(std::string file, int line, const std::string& detail)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + detail),
      file_(std::move(file)), line_(line) {}

namespace {

std::string trim(const std::string& s) {
  std::size_t a = 0;
  std::size_t b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a])) != 0) {
    ++a;
  }
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1])) != 0) {
    --b;
  }
  return s.substr(a, b - a);
}

bool parse_double(const std::string& field, double& out) {
  const std::string f = trim(field);
  if (f.empty()) {
    return false;
  }
  errno = 0;
  char* end = nullptr;
  out = std::strtod(f.c_str(), &end);
  return end == f.c_str() + f.size() && errno == 0;
}

}  // namespace

TorqueTable TorqueTable::load(const std::string& path, int n_wheels) {
  std::ifstream in(path);
  if (!in) {
    throw CsvError(path, 0, "cannot open torque table");
  }
  return parse(in, path, n_wheels);
}

TorqueTable TorqueTable::parse(std::istream& in, const std::string& name, int n_wheels) {
  if (n_wheels < 1 || n_wheels > kMaxWheels) {
    throw CsvError(name, 0, "torque table needs a scenario with 1..4 wheels");
  }
  TorqueTable tt;
  tt.n_ = n_wheels;
  std::string line;
  int lineno = 0;
  bool seen_data = false;
  bool seen_header = false;
  const std::size_t want = static_cast<std::size_t>(n_wheels) + 1U;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string l = trim(line);
    if (l.empty() || l[0] == '#') {
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream ss(l);
    std::string f;
    while (std::getline(ss, f, ',')) {
      fields.push_back(f);
    }
    if (!l.empty() && l.back() == ',') {
      fields.emplace_back();
    }
    if (!seen_data && !seen_header && std::isalpha(static_cast<unsigned char>(l[0])) != 0) {
      seen_header = true;
      if (fields.size() != want) {
        throw CsvError(name, lineno,
                       "header has " + std::to_string(fields.size()) + " columns, expected " + std::to_string(want) +
                           " (time + one torque per wheel)");
      }
      continue;
    }
    if (fields.size() != want) {
      throw CsvError(name, lineno,
                     "row has " + std::to_string(fields.size()) + " columns, expected " + std::to_string(want) +
                         " (time + one torque per wheel)");
    }
    Row r;
    for (std::size_t i = 0; i < want; ++i) {
      double v = 0.0;
      if (!parse_double(fields[i], v)) {
        throw CsvError(name, lineno, "column " + std::to_string(i + 1) + ": '" + trim(fields[i]) + "' is not a number");
      }
      if (!std::isfinite(v)) {
        throw CsvError(name, lineno, "column " + std::to_string(i + 1) + ": value is not finite");
      }
      if (i == 0) {
        r.t = v;
      } else {
        r.torque[i - 1] = v;
      }
    }
    if (r.t < 0.0) {
      throw CsvError(name, lineno, "time must be >= 0");
    }
    if (!tt.rows_.empty() && r.t <= tt.rows_.back().t) {
      throw CsvError(name, lineno, "time must be strictly increasing");
    }
    tt.rows_.push_back(r);
    seen_data = true;
  }
  if (tt.rows_.empty()) {
    throw CsvError(name, 0, "torque table has no data rows");
  }
  return tt;
}

std::array<double, kMaxWheels> TorqueTable::at(double t) const {
  const double tol = 1e-9 * std::max(1.0, std::fabs(t));
  std::array<double, kMaxWheels> out{};
  // Binary search for the last row with row.t <= t + tol.
  std::size_t lo = 0;
  std::size_t hi = rows_.size();
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2U;
    if (rows_[mid].t <= t + tol) {
      lo = mid + 1U;
    } else {
      hi = mid;
    }
  }
  if (lo == 0) {
    return out;
  }
  return rows_[lo - 1U].torque;
}

}  // namespace adcs::sim
