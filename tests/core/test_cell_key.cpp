// detail::cell_key: hand-computed keys, negative indices (the case that was undefined
// behaviour with a signed shift), and distinct keys over a block around the origin.
#include "sylva/core/detail/cell_key.hpp"

#include <doctest/doctest.h>

#include <cstdint>
#include <set>

TEST_CASE("cell_key: x in the high 32 bits, y in the low 32, negative indices modulo 2^32") {
  using sylva::detail::cell_key;
  CHECK(cell_key(0, 0) == 0);
  CHECK(cell_key(1, 2) == (std::int64_t{1} << 32) + 2);
  CHECK(static_cast<std::uint64_t>(cell_key(-1, 5)) == 0xFFFFFFFF00000005ull);
  CHECK(static_cast<std::uint64_t>(cell_key(3, -1)) == 0x00000003FFFFFFFFull);
  CHECK(static_cast<std::uint64_t>(cell_key(-2, -3)) == 0xFFFFFFFEFFFFFFFDull);
  std::set<std::int64_t> keys;
  for (int x = -50; x <= 50; ++x)
    for (int y = -50; y <= 50; ++y) keys.insert(cell_key(x, y));
  CHECK(keys.size() == 101u * 101u);
}
