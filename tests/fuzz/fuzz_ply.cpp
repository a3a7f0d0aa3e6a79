// libFuzzer target for the PLY reader (sylva::io::Ply::read_buffer).
// Property checked besides "no crash / leak / UB": any input that reads without
// sylva::Error writes (ascii, binary LE, binary BE) and reads back to the same world
// coordinates and attribute values, bit for bit.
#include "sylva/io/ply.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace {

bool same_bits_or_nan(const sylva::Attribute& a, const sylva::Attribute& b) {
  if (a.type() != b.type() || a.size() != b.size() || a.name() != b.name()) return false;
  return std::visit(
      [&](const auto& va) {
        using V = std::decay_t<decltype(va)>;
        const V& vb = std::get<V>(b.storage());
        for (std::size_t i = 0; i < va.size(); ++i) {
          using T = typename V::value_type;
          if constexpr (std::is_floating_point_v<T>) {
            if (std::isnan(va[i]) && std::isnan(vb[i])) continue;  // ascii "nan" drops the payload
          }
          if (std::memcmp(&va[i], &vb[i], sizeof(T)) != 0) return false;
        }
        return true;
      },
      a.storage());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sylva::PointCloud c;
  try {
    c = sylva::io::Ply::read_buffer(reinterpret_cast<const char*>(data), size, "<fuzz>");
  } catch (const sylva::Error&) {
    return 0;
  }
  using Enc = sylva::io::PlyWriteOptions::Encoding;
  for (Enc enc : {Enc::ascii, Enc::binary_le, Enc::binary_be}) {
    for (bool dbl : {true, false}) {
      std::ostringstream os;
      try {
        sylva::io::Ply::write_stream(os, c, {enc, dbl}, "<fuzz-out>");
      } catch (const sylva::Error&) {
        continue;  // e.g. a property name with a NUL byte, or float overflow
      }
      const std::string s = os.str();
      const sylva::PointCloud d = sylva::io::Ply::read_buffer(s.data(), s.size(), "<round-trip>");
      if (d.size() != c.size() || d.attributes().size() != c.attributes().size()) std::abort();
      if (!dbl) continue;  // float positions are rounded; only check they read
      for (std::size_t i = 0; i < c.size(); ++i)
        for (int k = 0; k < 3; ++k)
          if (!(d.world(i)[k] == c.world(i)[k])) std::abort();
      for (std::size_t j = 0; j < c.attributes().size(); ++j)
        if (!same_bits_or_nan(c.attributes()[j], d.attributes()[j])) std::abort();
      if (d.metadata().crs != c.metadata().crs || d.metadata().comments != c.metadata().comments) std::abort();
    }
  }
  return 0;
}
