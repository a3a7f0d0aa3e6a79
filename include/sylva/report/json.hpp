#pragma once
/// @file json.hpp
/// @brief A small JSON value for machine-readable reports (write only, plus a
///        minimal parser for reading our own reports and truth manifests).

#include "sylva/core/error.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace sylva::report {

/// A JSON value: null, bool, number, string, array or object (keys kept sorted).
class Json {
public:
  enum class Kind { null, boolean, number, string, array, object };

  Json() = default;
  Json(std::nullptr_t) {}
  Json(bool b) : kind_(Kind::boolean), bool_(b) {}
  Json(int v) : kind_(Kind::number), num_(v) {}
  Json(long v) : kind_(Kind::number), num_(static_cast<double>(v)) {}
  Json(long long v) : kind_(Kind::number), num_(static_cast<double>(v)) {}
  Json(unsigned v) : kind_(Kind::number), num_(v) {}
  Json(unsigned long v) : kind_(Kind::number), num_(static_cast<double>(v)) {}
  Json(unsigned long long v) : kind_(Kind::number), num_(static_cast<double>(v)) {}
  Json(double v) : kind_(Kind::number), num_(v) {}
  Json(const char* s) : kind_(Kind::string), str_(s) {}
  Json(std::string s) : kind_(Kind::string), str_(std::move(s)) {}
  template <class T>
  Json(const std::vector<T>& v) : kind_(Kind::array) {
    for (const auto& x : v) arr_.emplace_back(x);
  }

  static Json array() { Json j; j.kind_ = Kind::array; return j; }
  static Json object() { Json j; j.kind_ = Kind::object; return j; }

  Kind kind() const { return kind_; }
  bool is_null() const { return kind_ == Kind::null; }

  /// Object member (creates the object / member as needed).
  Json& operator[](const std::string& key) {
    if (kind_ == Kind::null) kind_ = Kind::object;
    if (kind_ != Kind::object) fail("Json: not an object");
    return obj_[key];
  }
  const Json& at(const std::string& key) const {
    if (kind_ != Kind::object) fail("Json: not an object (looking for '", key, "')");
    auto it = obj_.find(key);
    if (it == obj_.end()) fail("Json: missing key '", key, "'");
    return it->second;
  }
  bool contains(const std::string& key) const { return kind_ == Kind::object && obj_.count(key) > 0; }
  const Json& at(std::size_t i) const {
    if (kind_ != Kind::array || i >= arr_.size()) fail("Json: index ", i, " out of range");
    return arr_[i];
  }
  std::size_t size() const { return kind_ == Kind::array ? arr_.size() : obj_.size(); }
  Json& push_back(Json v) {
    if (kind_ == Kind::null) kind_ = Kind::array;
    if (kind_ != Kind::array) fail("Json: not an array");
    arr_.push_back(std::move(v));
    return arr_.back();
  }
  double number() const {
    if (kind_ != Kind::number) fail("Json: not a number");
    return num_;
  }
  const std::string& string() const {
    if (kind_ != Kind::string) fail("Json: not a string");
    return str_;
  }
  bool boolean() const {
    if (kind_ != Kind::boolean) fail("Json: not a boolean");
    return bool_;
  }
  const std::map<std::string, Json>& items() const { return obj_; }
  const std::vector<Json>& elements() const { return arr_; }

  /// Serialises; `indent` < 0 gives one line. Non-finite numbers become null.
  std::string dump(int indent = 2) const {
    std::ostringstream os;
    write(os, indent, 0);
    return os.str();
  }

  /// Parses JSON text; throws sylva::Error with the byte offset on malformed input.
  static Json parse(const std::string& text) {
    std::size_t pos = 0;
    Json j = parse_value(text, pos, 0);
    skip_ws(text, pos);
    if (pos != text.size()) fail("JSON: trailing characters at byte ", pos);
    return j;
  }

private:
  static void write_string(std::ostream& os, const std::string& s) {
    os << '"';
    for (unsigned char c : s) {
      switch (c) {
        case '"': os << "\\\""; break;
        case '\\': os << "\\\\"; break;
        case '\n': os << "\\n"; break;
        case '\r': os << "\\r"; break;
        case '\t': os << "\\t"; break;
        default:
          if (c < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", c);
            os << buf;
          } else {
            os << c;
          }
      }
    }
    os << '"';
  }
  void write(std::ostream& os, int indent, int depth) const {
    const std::string nl = indent >= 0 ? "\n" : "";
    auto pad = [&](int d) { return indent >= 0 ? std::string(static_cast<std::size_t>(indent * d), ' ') : std::string(); };
    switch (kind_) {
      case Kind::null: os << "null"; break;
      case Kind::boolean: os << (bool_ ? "true" : "false"); break;
      case Kind::number:
        if (!std::isfinite(num_)) {
          os << "null";
        } else if (num_ == std::floor(num_) && std::fabs(num_) < 9.007199254740992e15) {
          os << static_cast<long long>(num_);
        } else {
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.17g", num_);
          os << buf;
        }
        break;
      case Kind::string: write_string(os, str_); break;
      case Kind::array:
        if (arr_.empty()) { os << "[]"; break; }
        os << "[" << nl;
        for (std::size_t i = 0; i < arr_.size(); ++i) {
          os << pad(depth + 1);
          arr_[i].write(os, indent, depth + 1);
          os << (i + 1 < arr_.size() ? "," : "") << nl;
        }
        os << pad(depth) << "]";
        break;
      case Kind::object:
        if (obj_.empty()) { os << "{}"; break; }
        os << "{" << nl;
        {
          std::size_t i = 0;
          for (const auto& [k, v] : obj_) {
            os << pad(depth + 1);
            write_string(os, k);
            os << (indent >= 0 ? ": " : ":");
            v.write(os, indent, depth + 1);
            os << (++i < obj_.size() ? "," : "") << nl;
          }
        }
        os << pad(depth) << "}";
        break;
    }
  }
  static void skip_ws(const std::string& s, std::size_t& p) {
    while (p < s.size() && (s[p] == ' ' || s[p] == '\n' || s[p] == '\r' || s[p] == '\t')) ++p;
  }
  static Json parse_value(const std::string& s, std::size_t& p, int depth) {
    if (depth > 200) fail("JSON: nesting deeper than 200 at byte ", p);
    skip_ws(s, p);
    if (p >= s.size()) fail("JSON: unexpected end of text");
    const char c = s[p];
    if (c == '{') {
      Json o = object();
      ++p;
      skip_ws(s, p);
      if (p < s.size() && s[p] == '}') { ++p; return o; }
      for (;;) {
        skip_ws(s, p);
        if (p >= s.size() || s[p] != '"') fail("JSON: expected a key string at byte ", p);
        std::string key = parse_string(s, p);
        skip_ws(s, p);
        if (p >= s.size() || s[p] != ':') fail("JSON: expected ':' at byte ", p);
        ++p;
        o.obj_[key] = parse_value(s, p, depth + 1);
        skip_ws(s, p);
        if (p < s.size() && s[p] == ',') { ++p; continue; }
        if (p < s.size() && s[p] == '}') { ++p; return o; }
        fail("JSON: expected ',' or '}' at byte ", p);
      }
    }
    if (c == '[') {
      Json a = array();
      ++p;
      skip_ws(s, p);
      if (p < s.size() && s[p] == ']') { ++p; return a; }
      for (;;) {
        a.arr_.push_back(parse_value(s, p, depth + 1));
        skip_ws(s, p);
        if (p < s.size() && s[p] == ',') { ++p; continue; }
        if (p < s.size() && s[p] == ']') { ++p; return a; }
        fail("JSON: expected ',' or ']' at byte ", p);
      }
    }
    if (c == '"') return Json(parse_string(s, p));
    if (s.compare(p, 4, "true") == 0) { p += 4; return Json(true); }
    if (s.compare(p, 5, "false") == 0) { p += 5; return Json(false); }
    if (s.compare(p, 4, "null") == 0) { p += 4; return Json(); }
    const char* begin = s.c_str() + p;
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin) fail("JSON: unexpected character '", c, "' at byte ", p);
    p += static_cast<std::size_t>(end - begin);
    return Json(v);
  }
  static std::string parse_string(const std::string& s, std::size_t& p) {
    ++p;  // opening quote
    std::string out;
    while (p < s.size() && s[p] != '"') {
      if (s[p] == '\\') {
        ++p;
        if (p >= s.size()) break;
        switch (s[p]) {
          case 'n': out += '\n'; break;
          case 't': out += '\t'; break;
          case 'r': out += '\r'; break;
          case 'b': out += '\b'; break;
          case 'f': out += '\f'; break;
          case 'u': {
            if (p + 4 >= s.size()) fail("JSON: bad \\u escape at byte ", p);
            const unsigned cp = static_cast<unsigned>(std::stoul(s.substr(p + 1, 4), nullptr, 16));
            if (cp < 0x80) out += static_cast<char>(cp);
            else if (cp < 0x800) { out += static_cast<char>(0xC0 | (cp >> 6)); out += static_cast<char>(0x80 | (cp & 0x3F)); }
            else { out += static_cast<char>(0xE0 | (cp >> 12)); out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F)); out += static_cast<char>(0x80 | (cp & 0x3F)); }
            p += 4;
            break;
          }
          default: out += s[p];
        }
        ++p;
      } else {
        out += s[p++];
      }
    }
    if (p >= s.size()) fail("JSON: unterminated string");
    ++p;
    return out;
  }

  Kind kind_ = Kind::null;
  bool bool_ = false;
  double num_ = 0.0;
  std::string str_;
  std::vector<Json> arr_;
  std::map<std::string, Json> obj_;
};

}  // namespace sylva::report
