#pragma once
/// @file ply_read.hpp
/// @brief Internals of the PLY reader: walking the data section (ASCII and binary)
///        element by element, decoding the chosen element into a PointCloud.

#include "sylva/core/error.hpp"
#include "sylva/core/point_cloud.hpp"
#include "sylva/io/detail/ply_header.hpp"
#include "sylva/io/detail/text_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace sylva::io::detail {

/// True on a little-endian host.
inline bool host_is_little_endian() {
#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__)
  return __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
#else
  const std::uint16_t one = 1;
  unsigned char c = 0;
  std::memcpy(&c, &one, 1);
  return c == 1;
#endif
}

/// Where one property of the element being read goes.
struct PlySink {
  int axis = -1;                 ///< 0,1,2: x,y,z position
  unsigned char* column = nullptr;  ///< raw column storage (same type as the property), or null
};

/// Reads a binary value of type `t` at `p` (byte order swapped when `swap`) as double.
inline double ply_binary_as_double(const unsigned char* p, PlyType t, bool swap) {
  unsigned char b[8];
  const std::size_t s = ply_type_size(t);
  std::memcpy(b, p, s);
  if (swap) std::reverse(b, b + s);
  auto get = [&](auto v) {
    std::memcpy(&v, b, sizeof(v));
    return static_cast<double>(v);
  };
  switch (t) {
    case PlyType::i8: return get(std::int8_t{});
    case PlyType::u8: return get(std::uint8_t{});
    case PlyType::i16: return get(std::int16_t{});
    case PlyType::u16: return get(std::uint16_t{});
    case PlyType::i32: return get(std::int32_t{});
    case PlyType::u32: return get(std::uint32_t{});
    case PlyType::f32: return get(float{});
    case PlyType::f64: return get(double{});
    case PlyType::i64: return get(std::int64_t{});
    case PlyType::u64: return get(std::uint64_t{});
  }
  return 0.0;
}

/// Reads a binary list length (integer type `t`); false when it is negative.
inline bool ply_binary_count(const unsigned char* p, PlyType t, bool swap, std::uint64_t& count, long long& negative) {
  unsigned char b[8];
  const std::size_t s = ply_type_size(t);
  std::memcpy(b, p, s);
  if (swap) std::reverse(b, b + s);
  auto get_signed = [&](auto v) {
    std::memcpy(&v, b, sizeof(v));
    if (v < 0) {
      negative = static_cast<long long>(v);
      return false;
    }
    count = static_cast<std::uint64_t>(v);
    return true;
  };
  auto get_unsigned = [&](auto v) {
    std::memcpy(&v, b, sizeof(v));
    count = static_cast<std::uint64_t>(v);
    return true;
  };
  switch (t) {
    case PlyType::i8: return get_signed(std::int8_t{});
    case PlyType::u8: return get_unsigned(std::uint8_t{});
    case PlyType::i16: return get_signed(std::int16_t{});
    case PlyType::u16: return get_unsigned(std::uint16_t{});
    case PlyType::i32: return get_signed(std::int32_t{});
    case PlyType::u32: return get_unsigned(std::uint32_t{});
    case PlyType::i64: return get_signed(std::int64_t{});
    case PlyType::u64: return get_unsigned(std::uint64_t{});
    case PlyType::f32:
    case PlyType::f64: break;  // rejected by the header parser
  }
  count = 0;
  return true;
}

/// Walks (and, with sinks, decodes) the binary records of element `e` starting at
/// byte `pos`; on return `pos` is the byte after its last record. `xyz` receives
/// positions (3 per record) when sinks are given.
inline void ply_read_binary_element(const PlyElement& e, const unsigned char* data, std::size_t n, std::size_t& pos,
                                    bool swap, const std::vector<PlySink>* sinks, double* xyz,
                                    const std::string& name) {
  if (e.count == 0 || e.properties.empty()) return;
  const std::size_t min_size = e.min_binary_size();
  const std::size_t remaining = n - pos;
  if (!e.has_lists()) {
    if (e.count > remaining / min_size)
      fail(name, ": header declares ", e.count, " ", ply_element_noun(e.name), ", data ends after ",
           remaining / min_size, " (", min_size, " bytes each from byte ", pos, "; file ends at byte ", n, ")");
  } else if (e.count > remaining / min_size) {
    fail(name, ": header declares ", e.count, " ", ply_element_noun(e.name), " of at least ", min_size,
         " bytes each, but only ", remaining, " bytes follow byte ", pos, " (room for at most ", remaining / min_size,
         ")");
  }
  const std::size_t np = e.properties.size();
  for (std::uint64_t i = 0; i < e.count; ++i) {
    for (std::size_t j = 0; j < np; ++j) {
      const PlyProperty& p = e.properties[j];
      if (p.is_list) {
        const std::size_t cs = ply_type_size(p.count_type);
        if (n - pos < cs)
          fail(name, ": header declares ", e.count, " ", ply_element_noun(e.name), ", data ends after ", i,
               " (in ", e.name, " ", i, ", byte ", pos, ")");
        std::uint64_t count = 0;
        long long negative = 0;
        if (!ply_binary_count(data + pos, p.count_type, swap, count, negative))
          fail(name, ": ", e.name, " ", i, " (byte ", pos, "): list '", p.name, "' has a negative count ", negative);
        pos += cs;
        const std::size_t is = ply_type_size(p.type);
        if (count > (n - pos) / is)
          fail(name, ": ", e.name, " ", i, " (byte ", pos - cs, "): list '", p.name, "' of ", count,
               " items runs past the end of the data (file ends at byte ", n, ")");
        pos += static_cast<std::size_t>(count) * is;
        continue;
      }
      const std::size_t s = ply_type_size(p.type);
      if (n - pos < s)
        fail(name, ": header declares ", e.count, " ", ply_element_noun(e.name), ", data ends after ", i, " (in ",
             e.name, " ", i, ", byte ", pos, ")");
      if (sinks) {
        const PlySink& sink = (*sinks)[j];
        if (sink.axis >= 0) {
          const double v = ply_binary_as_double(data + pos, p.type, swap);
          if (!std::isfinite(v))
            fail(name, ": ", e.name, " ", i, " (byte ", pos, "): ", p.name, " is ", non_finite_name(v));
          xyz[3 * i + static_cast<std::uint64_t>(sink.axis)] = v;
        } else if (sink.column) {
          unsigned char* dst = sink.column + i * s;
          std::memcpy(dst, data + pos, s);
          if (swap) std::reverse(dst, dst + s);
        }
      }
      pos += s;
    }
  }
}

/// Token reader over ASCII PLY data that counts lines.
struct PlyAsciiCursor {
  const char* p;
  const char* end;
  std::size_t line;  ///< line of the last token returned (1-based, whole file)

  bool next(std::string_view& tok) {
    const std::size_t last = line;
    while (p < end && is_space(*p)) {
      if (*p == '\n') ++line;
      ++p;
    }
    if (p == end) {
      line = last;  // report the line of the last token, not the one after the final newline
      return false;
    }
    const char* b = p;
    while (p < end && !is_space(*p)) ++p;
    tok = std::string_view(b, static_cast<std::size_t>(p - b));
    return true;
  }
};

/// Parses an ASCII token as PLY type `t` and stores it at `dst` (raw, host order), or
/// as double in `as_double` when `dst` is null.
inline ParseStatus ply_parse_ascii(std::string_view tok, PlyType t, unsigned char* dst, double* as_double) {
  auto integer = [&](auto v) {
    const ParseStatus st = parse_int(tok, v);
    if (st != ParseStatus::ok) return st;
    if (dst) std::memcpy(dst, &v, sizeof(v));
    if (as_double) *as_double = static_cast<double>(v);
    return ParseStatus::ok;
  };
  auto real = [&](auto v) {
    const ParseStatus st = parse_float(tok, v);
    if (st != ParseStatus::ok) return st;
    if (dst) std::memcpy(dst, &v, sizeof(v));
    if (as_double) *as_double = static_cast<double>(v);
    return ParseStatus::ok;
  };
  switch (t) {
    case PlyType::i8: return integer(std::int8_t{});
    case PlyType::u8: return integer(std::uint8_t{});
    case PlyType::i16: return integer(std::int16_t{});
    case PlyType::u16: return integer(std::uint16_t{});
    case PlyType::i32: return integer(std::int32_t{});
    case PlyType::u32: return integer(std::uint32_t{});
    case PlyType::i64: return integer(std::int64_t{});
    case PlyType::u64: return integer(std::uint64_t{});
    case PlyType::f32: return real(float{});
    case PlyType::f64: return real(double{});
  }
  return ParseStatus::not_a_number;
}

/// Walks (and, with sinks, decodes) the ASCII records of element `e`.
inline void ply_read_ascii_element(const PlyElement& e, PlyAsciiCursor& cur, const std::vector<PlySink>* sinks,
                                   double* xyz, const std::string& name) {
  if (e.count == 0 || e.properties.empty()) return;
  // Each token takes at least one character and one separator: a lying count is
  // caught before anything is allocated or walked.
  const std::size_t remaining = static_cast<std::size_t>(cur.end - cur.p);
  const std::size_t per_record = 2 * e.min_tokens();
  if (e.count > (remaining + 1) / per_record)
    fail(name, ": header declares ", e.count, " ", ply_element_noun(e.name), ", but the ", remaining,
         " bytes of data from line ", cur.line, " hold at most ", (remaining + 1) / per_record);
  std::string_view tok;
  for (std::uint64_t i = 0; i < e.count; ++i) {
    for (std::size_t j = 0; j < e.properties.size(); ++j) {
      const PlyProperty& p = e.properties[j];
      if (!cur.next(tok))
        fail(name, ": header declares ", e.count, " ", ply_element_noun(e.name), ", data ends after ", i, " (line ",
             cur.line, ")");
      if (p.is_list) {
        std::uint64_t count = 0;
        long long neg = 0;
        const ParseStatus st = parse_int(tok, count);
        if (st != ParseStatus::ok) {
          if (parse_int(tok, neg) == ParseStatus::ok && neg < 0)
            fail(name, ": line ", cur.line, ": ", e.name, " ", i, ": list '", p.name, "' has a negative count ", neg);
          fail(name, ": line ", cur.line, ": ", e.name, " ", i, ": list '", p.name, "' count '", tok,
               "' is not a non-negative integer");
        }
        // The count must fit its declared type (a uchar count of 300 is corrupt data).
        unsigned char scratch[8];
        if (ply_parse_ascii(tok, p.count_type, scratch, nullptr) != ParseStatus::ok)
          fail(name, ": line ", cur.line, ": ", e.name, " ", i, ": list '", p.name, "' count ", tok,
               " is out of range for ", ply_type_name(p.count_type));
        const std::size_t start_line = cur.line;
        for (std::uint64_t k = 0; k < count; ++k)
          if (!cur.next(tok))
            fail(name, ": line ", start_line, ": ", e.name, " ", i, ": list '", p.name, "' of ", count,
                 " items runs past the end of the data (", k, " items found)");
        continue;
      }
      if (!sinks) continue;
      const PlySink& sink = (*sinks)[j];
      if (sink.axis < 0 && !sink.column) continue;
      double v = 0.0;
      const ParseStatus st = ply_parse_ascii(tok, p.type, sink.column ? sink.column + i * ply_type_size(p.type) : nullptr,
                                             sink.axis >= 0 ? &v : nullptr);
      if (st == ParseStatus::not_a_number)
        fail(name, ": line ", cur.line, ": ", e.name, " ", i, ": ", p.name, " value '", tok, "' is not a",
             ply_type_is_integer(p.type) ? "n integer" : " number");
      if (st == ParseStatus::out_of_range)
        fail(name, ": line ", cur.line, ": ", e.name, " ", i, ": ", p.name, " value '", tok, "' is out of range for ",
             ply_type_name(p.type));
      if (sink.axis >= 0) {
        if (!std::isfinite(v)) fail(name, ": line ", cur.line, ": ", e.name, " ", i, ": ", p.name, " is ", non_finite_name(v));
        xyz[3 * i + static_cast<std::uint64_t>(sink.axis)] = v;
      }
    }
  }
}

/// Reads element `element` of a PLY buffer into a PointCloud (see sylva::io::Ply).
inline PointCloud read_ply_buffer(const char* data, std::size_t n, const std::string& name,
                                  const std::string& element) {
  const PlyHeader h = parse_ply_header(data, n, name);
  std::size_t target = h.elements.size();
  for (std::size_t i = 0; i < h.elements.size(); ++i)
    if (h.elements[i].name == element) target = i;
  if (target == h.elements.size()) {
    std::string names;
    for (const auto& e : h.elements) names += (names.empty() ? "" : ", ") + e.name;
    fail(name, ": no element '", element, "' in the header (elements: ", names.empty() ? "none" : names, ")");
  }
  const PlyElement& te = h.elements[target];
  static const char* axes[3] = {"x", "y", "z"};
  for (const char* a : axes) {
    const PlyProperty* p = te.find(a);
    if (!p) fail(name, ": line ", te.line, ": element '", te.name, "' has no property '", a, "'");
    if (p->is_list) fail(name, ": line ", p->line, ": property '", a, "' of element '", te.name, "' is a list, expected a scalar");
  }

  // Walk the elements before the target (their sizes follow from the header; lists are
  // walked record by record). Elements after the target are not read.
  const bool ascii = h.encoding == PlyEncoding::ascii;
  const bool swap = (h.encoding == PlyEncoding::binary_le) != host_is_little_endian();
  const auto* bytes = reinterpret_cast<const unsigned char*>(data);
  std::size_t pos = h.data_offset;
  PlyAsciiCursor cur{data + h.data_offset, data + n, h.lines + 1};
  for (std::size_t i = 0; i < target; ++i) {
    if (ascii)
      ply_read_ascii_element(h.elements[i], cur, nullptr, nullptr, name);
    else
      ply_read_binary_element(h.elements[i], bytes, n, pos, swap, nullptr, nullptr, name);
  }

  // Size check before allocating anything for the target (a lying count throws here).
  const std::size_t remaining = ascii ? static_cast<std::size_t>(cur.end - cur.p) : n - pos;
  const std::size_t per_record = ascii ? 2 * te.min_tokens() : te.min_binary_size();
  if (te.count > (remaining + (ascii ? 1 : 0)) / per_record) {
    if (ascii || te.has_lists())
      fail(name, ": header declares ", te.count, " ", ply_element_noun(te.name), ", but the ", remaining,
           " bytes of data left hold at most ", (remaining + (ascii ? 1 : 0)) / per_record);
    fail(name, ": header declares ", te.count, " ", ply_element_noun(te.name), ", data ends after ",
         remaining / per_record, " (", per_record, " bytes each from byte ", pos, "; file ends at byte ", n, ")");
  }
  const std::size_t count = static_cast<std::size_t>(te.count);

  PointCloud cloud(count);
  std::vector<PlySink> sinks(te.properties.size());
  for (std::size_t j = 0; j < te.properties.size(); ++j) {
    const PlyProperty& p = te.properties[j];
    if (p.is_list) continue;  // list properties of the point element are skipped
    if (p.name == "x" || p.name == "y" || p.name == "z") {
      sinks[j].axis = p.name[0] - 'x';
      continue;
    }
    cloud.add(p.name, ply_to_attribute(p.type));
  }
  // Column pointers only after every column exists (adding moves the Attribute objects).
  for (std::size_t j = 0; j < te.properties.size(); ++j) {
    const PlyProperty& p = te.properties[j];
    if (p.is_list || sinks[j].axis >= 0) continue;
    sinks[j].column = std::visit([](auto& v) { return reinterpret_cast<unsigned char*>(v.data()); },
                                 cloud.attribute(p.name)->storage());
  }
  if (ascii)
    ply_read_ascii_element(te, cur, &sinks, cloud.data(), name);
  else
    ply_read_binary_element(te, bytes, n, pos, swap, &sinks, cloud.data(), name);

  if (h.has_offset) {
    cloud.set_origin(h.offset);  // stored x,y,z are relative to the offset
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector3d w = cloud.world(i);
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(w[k]))
          fail(name, ": ", te.name, " ", i, ": ", axes[k], " + sylva_offset is ", non_finite_name(w[k]));
    }
  } else {
    localize_positions(cloud, h.has_origin, h.origin);
  }
  cloud.metadata().source_format = "ply";
  cloud.metadata().crs = h.crs;
  cloud.metadata().comments = h.comments;
  return cloud;
}

}  // namespace sylva::io::detail
