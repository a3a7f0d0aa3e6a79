// Oracle: write then read back (17 digits round-trip exactly); malformed files by hand.
#include "sylva/features/feature_table.hpp"

#include <doctest/doctest.h>

#include <fstream>

using namespace sylva::features;

TEST_CASE("feature_table: CSV round trip and malformed files") {
  FeatureTable t;
  t.names = {"linearity", "sum"};
  t.rows = 3;
  t.values = {0.1, 1e-7, 1.0 / 3.0, 12345.678901234567, -0.0, 2.5};
  t.valid = {1, 0, 1};
  const std::string path = std::string(SYLVA_TEST_TMP) + "/feature_table.csv";
  CsvWriteOptions o;
  o.precision = 17;
  write_csv(path, t, o);
  const auto r = read_csv(path);
  CHECK(r.names == t.names);
  CHECK(r.rows == 3);
  CHECK(r.values == t.values);
  CHECK(r.valid == t.valid);
  CHECK(t.column("sum") == 1);
  CHECK_THROWS_WITH_AS(t.column("nope"), doctest::Contains("no column 'nope' (columns: linearity, sum)"), sylva::Error);
  CHECK(t.select({"sum"}).values == std::vector<double>{1e-7, 12345.678901234567, 2.5});

  const std::string bad = std::string(SYLVA_TEST_TMP) + "/feature_table_bad.csv";
  std::ofstream(bad) << "a,b\n1,2\n3,x\n";
  CHECK_THROWS_WITH_AS(read_csv(bad), doctest::Contains("line 3, column 'b': 'x' is not a number"), sylva::Error);
  std::ofstream(bad) << "a,b\n1,2,3\n";
  CHECK_THROWS_WITH_AS(read_csv(bad), doctest::Contains("line 2 has more than the 2 fields"), sylva::Error);
  std::ofstream(bad) << "a,b\n1\n";
  CHECK_THROWS_WITH_AS(read_csv(bad), doctest::Contains("line 2 has 1 fields, the header has 2"), sylva::Error);
  CHECK_THROWS_WITH_AS(read_csv(bad + ".missing"), doctest::Contains("cannot open"), sylva::Error);
}
