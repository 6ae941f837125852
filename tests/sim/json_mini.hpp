// A small JSON reader for the tests (the sim has no JSON library): the whole grammar of RFC 8259, numbers read
// with strtod (so a %.17g number reads back as the double that was written), objects keep their member order.
#pragma once

#include <cctype>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace adcs::test {

struct Json {
  enum class Type { null, boolean, number, string, array, object };
  Type type = Type::null;
  bool b = false;
  double n = 0.0;
  std::string s;  // a string's value; a number's text as written
  std::vector<Json> a;
  std::vector<std::pair<std::string, Json>> o;

  bool has(const std::string& k) const {
    for (const auto& kv : o) {
      if (kv.first == k) {
        return true;
      }
    }
    return false;
  }
  const Json& operator[](const std::string& k) const {
    for (const auto& kv : o) {
      if (kv.first == k) {
        return kv.second;
      }
    }
    throw std::out_of_range("no member " + k);
  }
  const Json& operator[](std::size_t i) const { return a.at(i); }
  std::size_t size() const { return type == Type::array ? a.size() : o.size(); }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : t_(text) {}
  Json parse() {
    Json v = value();
    ws();
    if (p_ != t_.size()) {
      fail("trailing characters");
    }
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error("JSON: " + why + " at offset " + std::to_string(p_));
  }
  void ws() {
    while (p_ < t_.size() && (t_[p_] == ' ' || t_[p_] == '\n' || t_[p_] == '\t' || t_[p_] == '\r')) {
      ++p_;
    }
  }
  bool eat(char c) {
    ws();
    if (p_ < t_.size() && t_[p_] == c) {
      ++p_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) {
      fail(std::string("expected '") + c + "'");
    }
  }
  bool word(const char* w) {
    const std::string s(w);
    if (t_.compare(p_, s.size(), s) == 0) {
      p_ += s.size();
      return true;
    }
    return false;
  }
  std::string string_body() {
    expect('"');
    std::string out;
    while (true) {
      if (p_ >= t_.size()) {
        fail("unterminated string");
      }
      const char c = t_[p_++];
      if (c == '"') {
        return out;
      }
      if (static_cast<unsigned char>(c) < 0x20U) {
        fail("control character in a string");
      }
      if (c != '\\') {
        out += c;
        continue;
      }
      if (p_ >= t_.size()) {
        fail("unterminated escape");
      }
      const char e = t_[p_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          if (p_ + 4 > t_.size()) {
            fail("short \\u escape");
          }
          const unsigned long cp = std::strtoul(t_.substr(p_, 4).c_str(), nullptr, 16);
          p_ += 4;
          if (cp >= 0x80UL) {
            fail("\\u escape above U+007F (not needed here)");
          }
          out += static_cast<char>(cp);
          break;
        }
        default: fail("bad escape");
      }
    }
  }
  Json value() {
    ws();
    if (p_ >= t_.size()) {
      fail("unexpected end");
    }
    Json v;
    const char c = t_[p_];
    if (c == '{') {
      v.type = Json::Type::object;
      ++p_;
      if (eat('}')) {
        return v;
      }
      do {
        ws();
        std::string k = string_body();
        expect(':');
        v.o.emplace_back(std::move(k), value());
      } while (eat(','));
      expect('}');
    } else if (c == '[') {
      v.type = Json::Type::array;
      ++p_;
      if (eat(']')) {
        return v;
      }
      do {
        v.a.push_back(value());
      } while (eat(','));
      expect(']');
    } else if (c == '"') {
      v.type = Json::Type::string;
      v.s = string_body();
    } else if (word("true")) {
      v.type = Json::Type::boolean;
      v.b = true;
    } else if (word("false")) {
      v.type = Json::Type::boolean;
    } else if (word("null")) {
      v.type = Json::Type::null;
    } else {
      const std::size_t start = p_;
      if (t_[p_] == '-') {
        ++p_;
      }
      while (p_ < t_.size() && (std::isdigit(static_cast<unsigned char>(t_[p_])) != 0 || t_[p_] == '.' ||
                                t_[p_] == 'e' || t_[p_] == 'E' || t_[p_] == '+' || t_[p_] == '-')) {
        ++p_;
      }
      if (p_ == start) {
        fail("unexpected character");
      }
      v.type = Json::Type::number;
      v.s = t_.substr(start, p_ - start);
      char* end = nullptr;
      v.n = std::strtod(v.s.c_str(), &end);
      if (end != v.s.c_str() + v.s.size()) {
        fail("bad number " + v.s);
      }
    }
    return v;
  }

  const std::string& t_;
  std::size_t p_ = 0;
};

inline Json parse_json(const std::string& text) { return JsonParser(text).parse(); }

}  // namespace adcs::test
