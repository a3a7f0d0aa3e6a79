#include "sylva/filter/evaluation.hpp"
#include "sylva/filter/tin_densify_stream.hpp"
#include "sylva/io/las.hpp"

#include "synthetic.hpp"

#include <doctest/doctest.h>

#include <filesystem>

using namespace sylva;

namespace {
std::size_t disagreements(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  std::size_t d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d += a[i] != b[i];
  return d;
}
PointCloud to_cloud(const sylva::test::LabelledCloud& c, const Eigen::Vector3d& origin) {
  PointCloud pc;
  pc.set_origin(origin);
  for (const auto& p : c.points) pc.push_back_local(p);
  pc.metadata().scale = Eigen::Vector3d::Constant(0.001);
  return pc;
}
}  // namespace

TEST_CASE("tin_densify_las: streamed tiles give the labels of the in-memory tiled run") {
  const auto scene = sylva::test::synthetic_scene(160, 3, 11);
  const std::string path = std::string(SYLVA_TEST_TMP) + "/filter_stream.las";
  io::Las::write(path, to_cloud(scene, Eigen::Vector3d(5e5, 7e6, 100)));
  const PointCloud cloud = io::Las::read(path);
  REQUIRE(cloud.size() == scene.points.size());

  filter::TinDensifyOptions o;
  o.tile_size_m = 50;
  const auto mem = filter::tin_densify(exec::par{2}, cloud, o);
  const std::string tmp = std::string(SYLVA_TEST_TMP) + "/filter_stream_tmp";
  std::filesystem::create_directories(tmp);
  filter::TinStreamOptions so;
  so.chunk_points = 7000;     // many chunks
  so.buffer_points = 20000;   // many flushes
  so.temp_dir = tmp;
  const auto st = filter::tin_densify_las(exec::par{2}, path, o, so);
  CHECK(st.points == cloud.size());
  CHECK(st.tile_count == mem.tile_count);
  CHECK(disagreements(st.surface, mem.surface) == 0);
  CHECK(st.surface_count == mem.surface_count);
  CHECK(st.max_tile_points > 0);
  CHECK(st.max_tile_points < cloud.size());
  // the temporary folder is left empty
  CHECK(std::filesystem::is_empty(tmp));
  // and the streamed labels still classify the scene well
  const auto e = filter::filter_errors(scene.ground, st.surface);
  MESSAGE("streamed tiled run: total error " << e.total_pct << " %, " << st.tile_count << " tiles, largest "
                                             << st.max_tile_points << " points");
  CHECK(e.total_pct < 2.0);
}

TEST_CASE("tin_densify_stream: degenerate and bad sources") {
  struct VecReader {
    std::vector<Eigen::Vector3d> pts;
    std::size_t at = 0;
    bool read(PointCloud& chunk, std::size_t max) {
      chunk = PointCloud();
      for (; at < pts.size() && chunk.size() < max; ++at) chunk.push_back_local(pts[at]);
      return chunk.size() > 0;
    }
  };
  auto run = [](std::vector<Eigen::Vector3d> pts) {
    return filter::tin_densify_stream(exec::seq{}, [pts] { return VecReader{pts}; }, filter::TinDensifyOptions{});
  };
  CHECK(run({}).surface.empty());
  auto message = [&](std::vector<Eigen::Vector3d> pts) {
    try {
      run(std::move(pts));
    } catch (const sylva::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message({{1, 1, 1}}) == "tin_densify_stream: the 1 point is alone; a TIN needs three points not on one line");
  CHECK(message({{0, 0, 0}, {1, 1, 0}, {2, 2, 5}}) ==
        "tin_densify_stream: the 3 points are all on one line in x/y; a TIN needs three points not on one line");
  CHECK(message({{0, 0, 0}, {1, 0, 0}, {0, std::nan(""), 0}}) ==
        "tin_densify_stream: point 2 has a non-finite coordinate (0, nan, 0)");
  // a source that grows between the passes
  int calls = 0;
  try {
    filter::tin_densify_stream(
        exec::seq{},
        [&] {
          std::vector<Eigen::Vector3d> p = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
          if (calls++ > 0) p.emplace_back(5, 5, 0);
          return VecReader{p};
        },
        filter::TinDensifyOptions{});
    FAIL("no error");
  } catch (const sylva::Error& e) {
    CHECK(std::string(e.what()) == "tin_densify_stream: the source changed between the two passes (3 points, then 4)");
  }
  // a missing LAS file names the file
  try {
    filter::tin_densify_las(exec::seq{}, "/nonexistent/x.las", filter::TinDensifyOptions{});
    FAIL("no error");
  } catch (const sylva::Error& e) {
    CHECK(std::string(e.what()).find("/nonexistent/x.las") != std::string::npos);
  }
}
