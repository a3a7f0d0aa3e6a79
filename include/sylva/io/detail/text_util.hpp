#pragma once
/// @file text_util.hpp
/// @brief Internals shared by the PLY and XYZ/CSV readers and writers: locale-free
///        number parsing and formatting (std::from_chars / std::to_chars), reading a
///        whole file, and choosing a cloud origin that keeps local coordinates small.

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"

#include <Eigen/Core>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

namespace sylva::io::detail {

/// ASCII whitespace (space, tab, CR, LF, VT, FF); locale independent.
inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

/// `s` without leading/trailing ASCII whitespace.
inline std::string_view trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}

/// ASCII lower-case copy.
inline std::string lower(std::string_view s) {
  std::string r(s);
  for (char& c : r)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return r;
}

/// Result of parsing one number.
enum class ParseStatus { ok, not_a_number, out_of_range };

/// Parses all of `s` as a floating-point number (decimal or scientific, optional
/// leading '+', "nan"/"inf"/"infinity" accepted). Locale independent.
template <class F>
ParseStatus parse_float(std::string_view s, F& out) {
  static_assert(std::is_floating_point_v<F>, "parse_float needs float or double");
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s.front() == '-' || s.front() == '+')) return ParseStatus::not_a_number;
  }
  if (s.empty()) return ParseStatus::not_a_number;
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, out, std::chars_format::general);
  if (r.ptr != end) return ParseStatus::not_a_number;
  // Overflow (1e400) and underflow (1e-400) both: the value has no F representation.
  if (r.ec == std::errc::result_out_of_range) return ParseStatus::out_of_range;
  if (r.ec != std::errc()) return ParseStatus::not_a_number;
  return ParseStatus::ok;
}

/// Parses all of `s` as a decimal integer of type I (optional leading '+').
template <class I>
ParseStatus parse_int(std::string_view s, I& out) {
  static_assert(std::is_integral_v<I>, "parse_int needs an integer type");
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s.front() == '-' || s.front() == '+')) return ParseStatus::not_a_number;
  }
  if (s.empty()) return ParseStatus::not_a_number;
  const char* end = s.data() + s.size();
  // "-0" for an unsigned type is 0; from_chars rejects a '-' for unsigned types.
  if constexpr (std::is_unsigned_v<I>) {
    if (s.front() == '-') {
      long long v = 0;
      const auto r = std::from_chars(s.data(), end, v);
      if (r.ptr != end) return ParseStatus::not_a_number;
      if (r.ec == std::errc() && v == 0) {
        out = 0;
        return ParseStatus::ok;
      }
      return ParseStatus::out_of_range;
    }
  }
  const auto r = std::from_chars(s.data(), end, out);
  if (r.ptr != end) {
    // "12abc" is not a number; but "1e3" or "2.0" is a number that is not an integer:
    // the caller decides (the XYZ reader accepts integral values written as reals).
    return ParseStatus::not_a_number;
  }
  if (r.ec == std::errc::result_out_of_range) return ParseStatus::out_of_range;
  if (r.ec != std::errc()) return ParseStatus::not_a_number;
  return ParseStatus::ok;
}

/// Shortest decimal text that parses back to exactly `v` (std::to_chars).
template <class F>
std::string format_shortest(F v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

/// `v` with exactly `decimals` digits after the point (locale independent).
inline std::string format_fixed(double v, int decimals) {
  // Large enough for 1e308 with 17 decimals.
  std::array<char, 400> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) return format_shortest(v);
  return std::string(buf.data(), r.ptr);
}

/// Decimal text of an integer.
template <class I>
std::string format_int(I v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

/// The whole content of `path`; throws sylva::Error "<path>: cannot open (...)".
inline std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, ": cannot open for reading (", std::strerror(errno), ")");
  std::string data;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) fail(path, ": cannot determine the file size");
  in.seekg(0, std::ios::beg);
  data.resize(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(&data[0], size)) fail(path, ": read error after ", in.gcount(), " bytes");
  return data;
}

/// "NaN", "inf" or "-inf" for a non-finite value (for messages).
inline const char* non_finite_name(double v) {
  if (std::isnan(v)) return "NaN";
  return v > 0 ? "inf" : "-inf";
}

/// Makes `cloud`'s positions local. On entry the cloud holds world coordinates as its
/// local ones (finite, origin ignored). Per axis, the origin is `hint[k]` when
/// `has_hint`, else the minimum rounded down to a whole metre; local = world - origin.
/// The subtraction is checked: if origin + local does not give back every world value
/// bit for bit (huge extents, or a hint far from the data), that axis keeps origin 0
/// (local = world), so world coordinates always survive exactly.
/// Complexity O(n). Not thread-safe on the same cloud.
inline void localize_positions(PointCloud& cloud, bool has_hint, const Eigen::Vector3d& hint) {
  const std::size_t n = cloud.size();
  double* xyz = cloud.data();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < 3; ++k) {
    double o = 0.0;
    if (has_hint) {
      o = hint[static_cast<int>(k)];
    } else if (n > 0) {
      double mn = xyz[k];
      for (std::size_t i = 1; i < n; ++i) mn = std::min(mn, xyz[3 * i + k]);
      o = std::floor(mn);
    }
    bool exact = std::isfinite(o);
    for (std::size_t i = 0; exact && i < n; ++i) {
      const double w = xyz[3 * i + k];
      const double l = w - o;
      if (!std::isfinite(l) || !(o + l == w)) exact = false;
    }
    if (!exact) o = 0.0;
    origin[static_cast<int>(k)] = o;
    if (o != 0.0)
      for (std::size_t i = 0; i < n; ++i) xyz[3 * i + k] -= o;
  }
  cloud.set_origin(origin);
}

}  // namespace sylva::io::detail
