// libFuzzer target for the LAZ decoder: arbitrary bytes (seed it with the small
// files of data/laz, e.g. simple.laz and dbh.laz) read as LAZ from memory, whole
// file (1 and 2 threads) and streaming, which must agree. Any sylva::Error is an
// expected outcome; crashes, sanitizer reports, hangs and other exceptions are bugs.
//   CXX=clang++ cmake -S . -B build-fuzz -DSYLVA_BUILD_FUZZERS=ON -DSYLVA_BUILD_TESTS=OFF
//   ninja -C build-fuzz fuzz_laz
//   mkdir corpus && cp ../shared/data/laz/simple.laz ../shared/data/laz/dbh.laz corpus/
//   build-fuzz/tests/fuzz/fuzz_laz -max_total_time=600 -max_len=40000 corpus/
#include "sylva/io/laz.hpp"

#include <cstdint>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Headers declaring millions of points only cost the fuzzer time (the decoder
  // refuses chunks with more than 1024 points per compressed byte).
  if (size >= 111) {
    std::uint32_t legacy = 0;
    std::memcpy(&legacy, data + 107, 4);
    if (legacy > 200000) return 0;
  }
  if (size >= 255) {
    std::uint64_t count = 0;
    std::memcpy(&count, data + 247, 8);
    if (count > 200000) return 0;
  }
  sylva::PointCloud cloud;
  try {
    cloud = sylva::io::Las::read_memory(data, size, "fuzz.laz");
  } catch (const sylva::Error&) {
    return 0;
  }
  try {
    sylva::io::LasReadOptions two;
    two.threads = 2;
    const sylva::PointCloud par = sylva::io::Las::read_memory(data, size, "fuzz.laz", two);
    if (par.size() != cloud.size()) __builtin_trap();
    for (std::size_t i = 0; i < 3 * cloud.size(); ++i)
      if (std::memcmp(&par.data()[i], &cloud.data()[i], sizeof(double)) != 0) __builtin_trap();
    sylva::io::LasReader reader(data, size, "fuzz.laz");
    sylva::PointCloud chunk;
    std::size_t n = 0;
    while (reader.read(chunk, 4099)) n += chunk.size();
    if (n != cloud.size()) __builtin_trap();
  } catch (const sylva::Error&) {
    __builtin_trap();  // the whole-file read succeeded, so these must too
  }
  return 0;
}
