// libFuzzer target for the XYZ/CSV reader (sylva::io::Xyz::read_buffer).
// The first byte picks reader options (delimiter, header, column spec), the rest is
// the file. Property checked besides "no crash / leak / UB": any input that reads
// without sylva::Error writes (17 decimals) and reads back with the same number of
// points and attribute values, positions within rounding of 17 decimals.
#include "sylva/io/xyz.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t sel = data[0];
  sylva::io::XyzReadOptions opts;
  static const char delims[5] = {0, ',', ';', '\t', ' '};
  opts.delimiter = delims[(sel & 7) % 5];
  switch ((sel >> 3) & 3) {
    case 1: opts.header = true; break;
    case 2: opts.header = false; break;
    default: break;
  }
  switch ((sel >> 5) & 3) {
    case 1: opts.columns = {"x", "y", "z", "intensity:u16", "classification:u8", "label:i32", "t:f32"}; break;
    case 2: opts.columns = {"skip", "x", "y", "z", "v:i64", "w:u64"}; break;
    case 3: opts.skip_lines = 1; break;
    default: break;
  }
  sylva::PointCloud c;
  try {
    c = sylva::io::Xyz::read_buffer(reinterpret_cast<const char*>(data + 1), size - 1, "<fuzz>", opts);
  } catch (const sylva::Error&) {
    return 0;
  }
  std::ostringstream os;
  try {
    sylva::io::Xyz::write_stream(os, c, {',', true, 17}, "<fuzz-out>");
  } catch (const sylva::Error&) {
    return 0;  // attribute names a CSV header cannot hold
  }
  const std::string s = os.str();
  sylva::io::XyzReadOptions back;
  back.header = true;
  back.delimiter = ',';
  const sylva::PointCloud d = sylva::io::Xyz::read_buffer(s.data(), s.size(), "<round-trip>", back);
  if (d.size() != c.size() || d.attributes().size() != c.attributes().size()) std::abort();
  for (std::size_t i = 0; i < c.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double a = c.world(i)[k], b = d.world(i)[k];
      if (!(std::fabs(a - b) <= 1e-16 + 4e-16 * std::fabs(a))) std::abort();
    }
  for (std::size_t j = 0; j < c.attributes().size(); ++j) {
    const auto& a = c.attributes()[j];
    const auto& b = d.attributes()[j];
    if (a.name() != b.name()) std::abort();
    for (std::size_t i = 0; i < c.size(); ++i) {
      double va = a.as_double(i), vb = b.as_double(i);
      // float columns are written in float's shortest form and read back as f64
      if (a.type() == sylva::AttributeType::f32) vb = static_cast<double>(static_cast<float>(vb));
      if (std::isnan(va) && std::isnan(vb)) continue;
      if (!(va == vb)) std::abort();
    }
  }
  return 0;
}
