#include "scenario_toml.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace adcs::sim::detail {

bool Range::contains(double v) const { return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi; }

std::string Range::str() const {
  std::ostringstream o;
  o << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
  return o.str();
}

std::string line_of(const toml::node* n) {
  if (n == nullptr || !n->source().begin) {
    return "";
  }
  return " (line " + std::to_string(n->source().begin.line) + ")";
}

void Table::fail(Kind kind, const std::string& k, const std::string& detail, const toml::node* n) const {
  throw ScenarioError(kind, *file_, key(k), detail + line_of(n));
}

const toml::node* Table::mark(const std::string& k, LogAs log_as) {
  used_.insert(k);
  const toml::node* n = (t_ == nullptr) ? nullptr : t_->get(k);
  if (log_ != nullptr && log_as != LogAs::none) {
    (*log_)[key(k)] = KeyRead{n != nullptr, log_as == LogAs::list};
  }
  return n;
}

const toml::node* Table::take(const std::string& k) { return mark(k, LogAs::value); }

double Table::to_number(const toml::node* n, const std::string& k, Range r) const {
  double v = 0.0;
  if (const auto* f = n->as_floating_point()) {
    v = f->get();
  } else if (const auto* i = n->as_integer()) {
    v = static_cast<double>(i->get());
  } else {
    fail(Kind::wrong_type, k, "expected a number", n);
  }
  if (!r.contains(v)) {
    std::ostringstream o;
    o << "value " << v << " not in " << r.str();
    fail(Kind::out_of_range, k, o.str(), n);
  }
  return v;
}

double Table::number(const std::string& k, double def, Range r) {
  const toml::node* n = take(k);
  return (n == nullptr) ? def : to_number(n, k, r);
}

double Table::number_req(const std::string& k, Range r) {
  const toml::node* n = take(k);
  if (n == nullptr) {
    fail(Kind::missing_key, k, "required number " + r.str(), nullptr);
  }
  return to_number(n, k, r);
}

std::int64_t Table::integer(const std::string& k, std::int64_t def, std::int64_t lo, std::int64_t hi) {
  const toml::node* n = take(k);
  if (n == nullptr) {
    return def;
  }
  const auto* i = n->as_integer();
  if (i == nullptr) {
    fail(Kind::wrong_type, k, "expected an integer", n);
  }
  if (i->get() < lo || i->get() > hi) {
    fail(Kind::out_of_range, k,
         "value " + std::to_string(i->get()) + " not in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", n);
  }
  return i->get();
}

bool Table::boolean(const std::string& k, bool def) {
  const toml::node* n = take(k);
  if (n == nullptr) {
    return def;
  }
  const auto* b = n->as_boolean();
  if (b == nullptr) {
    fail(Kind::wrong_type, k, "expected a boolean", n);
  }
  return b->get();
}

std::string Table::string(const std::string& k, const std::string& def, const std::vector<std::string>& allowed) {
  const toml::node* n = take(k);
  if (n == nullptr) {
    return def;
  }
  const auto* s = n->as_string();
  if (s == nullptr) {
    fail(Kind::wrong_type, k, "expected a string", n);
  }
  const std::string v = s->get();
  if (!allowed.empty()) {
    bool ok = false;
    std::string list;
    for (const std::string& a : allowed) {
      ok = ok || (a == v);
      list += (list.empty() ? "" : ", ") + a;
    }
    if (!ok) {
      fail(Kind::out_of_range, k, "'" + v + "' is not one of {" + list + "}", n);
    }
  }
  return v;
}

std::vector<double> Table::numbers(const toml::node* n, const std::string& k, std::size_t count, Range r) const {
  const auto* a = n->as_array();
  if (a == nullptr || (count != 0 && a->size() != count)) {
    fail(Kind::wrong_type, k, "expected an array of " + std::to_string(count) + " numbers", n);
  }
  std::vector<double> out;
  for (const toml::node& e : *a) {
    out.push_back(to_number(&e, k, r));
  }
  return out;
}

Vec3 Table::vec3(const std::string& k, const Vec3& def, Range r) {
  const toml::node* n = take(k);
  if (n == nullptr) {
    return def;
  }
  const std::vector<double> v = numbers(n, k, 3, r);
  return Vec3(v[0], v[1], v[2]);
}

Vec3 Table::unit3(const std::string& k, const Vec3& def) {
  const toml::node* n = t_ ? t_->get(k) : nullptr;
  const Vec3 v = vec3(k, def, Range::closed(-1e6, 1e6));
  if (v.norm() < 1e-12) {
    fail(Kind::out_of_range, k, "direction must be non-zero", n);
  }
  return v.normalized();
}

Quat Table::quat(const std::string& k, const Quat& def) {
  const toml::node* n = take(k);
  if (n == nullptr) {
    return def;
  }
  const std::vector<double> v = numbers(n, k, 4, Range::closed(-1.0 - 1e-6, 1.0 + 1e-6));
  const Quat q(v[0], v[1], v[2], v[3]);
  if (std::fabs(q.norm() - 1.0) > 1e-6) {
    std::ostringstream o;
    o << "quaternion norm " << q.norm() << " differs from 1 by more than 1e-6";
    fail(Kind::out_of_range, k, o.str(), n);
  }
  return q.normalized();
}

Mat3 Table::inertia(const std::string& k, const Mat3& def, bool required, bool check_triangle) {
  const toml::node* n = take(k);
  if (n == nullptr) {
    if (required) {
      fail(Kind::missing_key, k, "required inertia matrix [kg m^2]", nullptr);
    }
    return def;
  }
  const auto* a = n->as_array();
  if (a == nullptr || a->size() != 3) {
    fail(Kind::wrong_type, k, "expected 3 numbers (diagonal) or a 3x3 array of arrays", n);
  }
  Mat3 J = Mat3::Zero();
  if ((*a)[0].is_array()) {
    for (std::size_t i = 0; i < 3; ++i) {
      const std::vector<double> row = numbers(&(*a)[i], k, 3, Range::closed(-1e9, 1e9));
      for (std::size_t j = 0; j < 3; ++j) {
        J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row[j];
      }
    }
  } else {
    const std::vector<double> d = numbers(n, k, 3, Range::closed(-1e9, 1e9));
    J.diagonal() = Vec3(d[0], d[1], d[2]);
  }
  const double tol = 1e-9 * J.cwiseAbs().maxCoeff();
  for (Eigen::Index i = 0; i < 3; ++i) {
    for (Eigen::Index j = i + 1; j < 3; ++j) {
      if (std::fabs(J(i, j) - J(j, i)) > tol) {
        std::ostringstream o;
        o << "inertia matrix is not symmetric: J(" << i << ", " << j << ") = " << J(i, j) << ", J(" << j << ", " << i
          << ") = " << J(j, i) << " (tolerance " << tol << " kg m^2)";
        fail(Kind::invalid, k, o.str(), n);
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> es(J);
  const Vec3 l = es.eigenvalues();
  if (l(0) <= 0.0) {
    std::ostringstream o;
    o << "inertia matrix is not positive definite: smallest principal moment " << l(0) << " kg m^2, must be > 0";
    fail(Kind::invalid, k, o.str(), n);
  }
  if (check_triangle && l(2) > l(0) + l(1) + 1e-9 * l(2)) {
    std::ostringstream o;
    o << "principal moments " << l(0) << ", " << l(1) << ", " << l(2)
      << " violate the triangle inequality (not a rigid body)";
    fail(Kind::invalid, k, o.str(), n);
  }
  return J;
}

Table Table::sub(const std::string& k) {
  const toml::node* n = mark(k, LogAs::none);  // a table is not a key: its keys are
  if (n == nullptr) {
    return Table(nullptr, key(k), file_, log_);
  }
  const auto* t = n->as_table();
  if (t == nullptr) {
    fail(Kind::wrong_type, k, "expected a table", n);
  }
  return Table(t, key(k), file_, log_);
}

std::vector<Table> Table::tables(const std::string& k) {
  const toml::node* n = mark(k, LogAs::list);
  std::vector<Table> out;
  if (n == nullptr) {
    return out;
  }
  const auto* a = n->as_array();
  if (a == nullptr) {
    fail(Kind::wrong_type, k, "expected an array of tables [[" + key(k) + "]]", n);
  }
  std::size_t idx = 0;
  for (const toml::node& e : *a) {
    const auto* t = e.as_table();
    if (t == nullptr) {
      fail(Kind::wrong_type, k, "expected an array of tables [[" + key(k) + "]]", &e);
    }
    out.emplace_back(t, key(k) + "[" + std::to_string(idx) + "]", file_, log_);
    ++idx;
  }
  return out;
}

std::vector<std::int64_t> Table::integers(const std::string& k, std::int64_t lo, std::int64_t hi) {
  const toml::node* n = take(k);
  if (n == nullptr) {
    fail(Kind::missing_key, k, "required array of integers", nullptr);
  }
  const auto* a = n->as_array();
  if (a == nullptr || a->empty()) {
    fail(Kind::wrong_type, k, "expected a non-empty array of integers", n);
  }
  std::vector<std::int64_t> out;
  for (const toml::node& e : *a) {
    const auto* i = e.as_integer();
    if (i == nullptr) {
      fail(Kind::wrong_type, k, "expected a non-empty array of integers", &e);
    }
    if (i->get() < lo || i->get() > hi) {
      fail(Kind::out_of_range, k,
           "index " + std::to_string(i->get()) + " not in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
           &e);
    }
    out.push_back(i->get());
  }
  return out;
}

void Table::finish() const {
  if (t_ == nullptr) {
    return;
  }
  for (const auto& kv : *t_) {
    const std::string k(kv.first.str());
    if (used_.count(k) == 0) {
      fail(Kind::unknown_key, k, "not a recognised key here (see docs/sim.md)", &kv.second);
    }
  }
}

void check_multiple(Table& t, const std::string& k, double value, double base, bool allow_zero) {
  if (allow_zero && value == 0.0) {
    return;
  }
  const double n = std::round(value / base);
  if (n < 1.0 || std::fabs(n * base - value) > 1e-9 * std::max(value, base)) {
    std::ostringstream o;
    o << "value " << value << " must be a positive integer multiple of " << base;
    t.fail(Kind::out_of_range, k, o.str(), nullptr);
  }
}

}  // namespace adcs::sim::detail
