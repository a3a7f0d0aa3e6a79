// M3C2 on real data against published results: the Autzen 2010/2023 ground pair of
// PDAL's test suite (shared/data/pdal_testdata/README.md). Oracles: PDAL's
// filters.m3c2 regression output (autzen-bmx-m3c2.txt, 103 core points) and its unit
// test values for 3 core points; a CloudCompare-style run (autzen-bmx-cc.txt).
#include "sylva/compare/m3c2.hpp"
#include "sylva/io/io.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace sylva;
using namespace sylva::compare;

namespace {
const std::string dir = std::string(SYLVA_DATA_DIR) + "/pdal_testdata/";

// CSV with a header line; returns the rows as numbers ("nan" allowed).
std::vector<std::vector<double>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    rows.push_back(row);
  }
  return rows;
}

bool have_data() {
  std::ifstream f(dir + "autzen-bmx-2010.las");
  return f.good();
}
}  // namespace

TEST_CASE("m3c2 on the Autzen pair: PDAL's 3-core unit test values") {
  if (!have_data()) {
    MESSAGE("skipped: " << dir << " not found");
    return;
  }
  const PointCloud c2010 = io::read(dir + "autzen-bmx-2010.las");
  const PointCloud c2023 = io::read(dir + "autzen-bmx-2023.las");
  std::vector<Eigen::Vector3d> cores;
  for (const auto& r : read_csv(dir + "autzen-bmx-cores.txt")) cores.emplace_back(r[0], r[1], r[2]);
  REQUIRE(cores.size() == 3);
  M3c2Options o;  // PDAL's M3C2FilterTest test1 parameters
  o.normal_radius_m = 5.24414;
  o.projection_radius_m = 10.4882815;
  o.cylinder_half_length_m = 2.763006;
  const M3c2Result r = m3c2(exec::par{2}, cores, c2010, c2023, o);
  const double dist[3] = {1.396, 0.670, 1.246}, lod[3] = {0.275, 0.140, 0.226};
  for (int i = 0; i < 3; ++i) {
    CHECK(r.status[i] == Status::ok);
    CHECK(r.distance_m[i] == doctest::Approx(dist[i]).epsilon(0).scale(0).epsilon(0.01 / dist[i]));
    CHECK(std::fabs(r.lod95_m[i] - lod[i]) < 0.01);
    CHECK(r.significant[i] == 1);
  }
  CHECK(r.count1[0] == 118);
  CHECK(r.count2[0] == 166);
  CHECK(std::fabs(r.std_dev1_m[0] - 0.732) < 0.001);
  CHECK(std::fabs(r.std_dev2_m[0] - 1.582) < 0.001);
}

TEST_CASE("m3c2 on the Autzen pair: 103 core points against PDAL's regression file and the CloudCompare-style run") {
  if (!have_data()) {
    MESSAGE("skipped: " << dir << " not found");
    return;
  }
  const PointCloud c2010 = io::read(dir + "autzen-bmx-2010.las");
  const PointCloud c2023 = io::read(dir + "autzen-bmx-2023.las");
  const auto pdal = read_csv(dir + "autzen-bmx-m3c2.txt");
  const auto cc = read_csv(dir + "autzen-bmx-cc.txt");
  std::vector<Eigen::Vector3d> cores;
  for (const auto& r : read_csv(dir + "autzen-bmx-largersample.txt")) cores.emplace_back(r[0], r[1], r[2]);
  REQUIRE(cores.size() == 103);
  REQUIRE(pdal.size() == 103);
  M3c2Options o;  // PDAL's verifyPoints parameters
  o.normal_radius_m = 1.390432;
  o.projection_radius_m = 2.890432;
  o.cylinder_half_length_m = 5.5;
  const M3c2Result r = m3c2(exec::par{2}, cores, c2010, c2023, o);
  std::vector<double> dp, dc;
  std::size_t count_match = 0, flagged = 0, flagged_nan_in_cc = 0;
  for (std::size_t i = 0; i < cores.size(); ++i) {
    REQUIRE(std::isfinite(r.distance_m[i]));
    // PDAL writes no result (counts 0, 0) exactly where we flag a core
    CHECK((r.status[i] != Status::ok) == (pdal[i][26] == 0 && pdal[i][27] == 0));
    if (r.status[i] != Status::ok) {
      ++flagged;
      // no normal: < 3 cloud-1 points in the normal sphere (CloudCompare: normal 0);
      // too few points: cloud 2 absent from the cylinder (CloudCompare: NaN)
      if (r.status[i] == Status::no_normal) CHECK((cc[i][25] == 0 && cc[i][26] == 0 && cc[i][27] == 0));
      if (r.status[i] == Status::too_few_points) {
        CHECK(r.count2[i] == 0);
        CHECK(r.count1[i] == static_cast<std::size_t>(cc[i][18]));
        flagged_nan_in_cc += !std::isfinite(cc[i][24]);
      }
      continue;
    }
    const double d = std::fabs(r.distance_m[i] - pdal[i][21]);
    dp.push_back(d);
    count_match += (r.count1[i] == static_cast<std::size_t>(pdal[i][26])) && (r.count2[i] == static_cast<std::size_t>(pdal[i][27]));
    if (std::isfinite(cc[i][24])) dc.push_back(std::fabs(r.distance_m[i] - cc[i][24]));
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double max_p = *std::max_element(dp.begin(), dp.end()), med_p = median(dp);
  const double max_p_rest = *std::max_element(dp.begin() + 1, dp.end());  // dp[0] is core 0
  MESSAGE("vs PDAL without core 0: max |diff| " << max_p_rest);
  CHECK(max_p_rest < 0.005);
  const double max_c = *std::max_element(dc.begin(), dc.end()), med_c = median(dc);
  MESSAGE("flagged: " << flagged << " (" << r.count(Status::no_normal) << " no normal, " << r.count(Status::too_few_points)
                        << " empty cylinder in cloud 2, all NaN in the CloudCompare-style file: " << flagged_nan_in_cc << ")");
  MESSAGE("vs PDAL (" << dp.size() << " cores): max |diff| " << max_p << ", median " << med_p << ", counts equal at " << count_match);
  MESSAGE("vs CloudCompare-style (" << dc.size() << " cores): max |diff| " << max_c << ", median " << med_c);
  // PDAL's own tolerance is 0.01; its core 0 leaves the core point itself out of
  // cloud 1's cylinder (a quirk: the core equals the file's first point), we keep it.
  std::size_t within = 0;
  for (double d : dp) within += d <= 0.01;
  CHECK(within + 1 >= dp.size());
  CHECK(flagged == 12);
  CHECK(flagged_nan_in_cc == r.count(Status::too_few_points));
  // core 0 is where PDAL dropped the core point itself (count1 11 vs our 12, as CloudCompare)
  CHECK(r.count1[0] == 12);
  CHECK(r.distance_m[0] == doctest::Approx(cc[0][24]).epsilon(0.001));
  CHECK(med_p < 0.002);
  CHECK(med_c < 0.05);
}
