// libFuzzer target for the LAS reader: parses arbitrary bytes from memory (whole-file
// and chunked streaming), and when they decode, checks that write -> read keeps every
// attribute. Any sylva::Error is an expected outcome; crashes, sanitizer reports and
// other exceptions are bugs. Crash inputs are kept in tests/data/fuzz/las/ and
// replayed by tests/io/test_las_errors.cpp.
#include "sylva/io/las.hpp"

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>

namespace {
// Same values: bit for bit when the types agree, else equal as doubles (a standard
// LAS field read back from an extra-bytes column of another type).
bool same_storage(const sylva::Attribute& a, const sylva::Attribute& b) {
  if (a.size() != b.size()) return false;
  if (a.type() != b.type()) {
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!(a.as_double(i) == b.as_double(i))) return false;
    return true;
  }
  return std::visit(
      [&](const auto& va) {
        using V = std::decay_t<decltype(va)>;
        const auto& vb = std::get<V>(b.storage());
        return va.empty() || std::memcmp(va.data(), vb.data(), va.size() * sizeof(va[0])) == 0;
      },
      a.storage());
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sylva::PointCloud cloud;
  try {
    cloud = sylva::io::Las::read_memory(data, size, "fuzz.las");
  } catch (const sylva::Error&) {
    return 0;
  }
  // Streaming reader over the same bytes must agree with the whole-file read.
  try {
    sylva::io::LasReader reader(data, size, "fuzz.las");
    sylva::PointCloud chunk;
    std::size_t n = 0;
    while (reader.read(chunk, 7)) n += chunk.size();
    if (n != cloud.size()) __builtin_trap();
  } catch (const sylva::Error&) {
    __builtin_trap();  // read_memory succeeded, so streaming must too
  }
  // Write and read back: attributes must be identical.
  static const std::string path = "/dev/shm/sylva_fuzz_las_" + std::to_string(::getpid()) + ".las";
  try {
    sylva::io::Las::write(path, cloud);
  } catch (const sylva::Error&) {
    return 0;  // e.g. a scale of 1e300 makes coordinates overflow to inf
  }
  sylva::PointCloud back;
  try {
    back = sylva::io::Las::read(path);
  } catch (const sylva::Error&) {
    __builtin_trap();  // we wrote something we cannot read
  }
  if (back.size() != cloud.size()) __builtin_trap();
  for (const auto& a : cloud.attributes()) {
    const sylva::Attribute* b = back.attribute(a.name());
    if (!b || !same_storage(a, *b)) __builtin_trap();
  }
  return 0;
}
