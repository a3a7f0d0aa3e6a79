// Track lengths of simulated tie points (PhotoBlockOptions::mean_views).
#include "sylva/sim/photogrammetry.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <set>

using namespace sylva::sim;

namespace {
Scene tracks_forest(double side, std::uint64_t seed) {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(side, side));
  so.terrain.roughness_m = 1.0;
  return make_scene(so, seed);
}
PhotoBlockOptions tracks_block(double mean_views) {
  PhotoBlockOptions o;
  o.altitude_agl_m = 60;
  o.tie_points_per_m2 = 0.4;
  o.mean_views = mean_views;
  return o;
}
}  // namespace

TEST_CASE("track length draw: min_views + geometric with the requested mean") {
  Rng rng(77);
  const int n = 200000;
  double sum = 0;
  std::map<int, int> hist;
  for (int i = 0; i < n; ++i) {
    const int k = detail::draw_track_length(4.0, 2, rng);
    REQUIRE(k >= 2);
    sum += k;
    hist[k]++;
  }
  CHECK(sum / n == doctest::Approx(4.0).epsilon(0.01));
  // P(n = 2 + g) = q (1 − q)^g with q = 1 / (1 + 2) (closed form)
  const double q = 1.0 / 3.0;
  for (int g = 0; g < 5; ++g) CHECK(hist[2 + g] / double(n) == doctest::Approx(q * std::pow(1 - q, g)).epsilon(0.03));
  CHECK(detail::draw_track_length(3.0, 3, rng) == 3);  // mean == min_views: always min_views
}

TEST_CASE("photo block: mean_views gives short tracks, a random subset of the seeing photos") {
  const Scene scene = tracks_forest(80, 3);
  const PhotoBlock all = simulate_photo_block(sylva::exec::par{2}, scene, tracks_block(0.0), 11);
  const PhotoBlock few = simulate_photo_block(sylva::exec::par{2}, scene, tracks_block(4.0), 11);
  REQUIRE(few.tie_points.size() > 1000);
  // candidates sit at the same places: the short track is a subset of the full one
  std::map<std::pair<double, double>, const TiePointTruth*> full;
  for (const auto& t : all.tie_points) full[{t.position_map_m.x(), t.position_map_m.y()}] = &t;
  std::size_t matched = 0, twos = 0, cross_line = 0;
  std::map<int, int> line_of;
  for (const auto& p : few.photos) line_of[p.id] = p.line;
  for (const auto& t : few.tie_points) {
    CHECK(t.observations.size() >= 2);
    twos += t.observations.size() == 2;
    std::set<int> lines;
    for (const auto& ob : t.observations) lines.insert(line_of[ob.photo_id]);
    cross_line += lines.size() > 1;
    for (std::size_t k = 1; k < t.observations.size(); ++k) CHECK(t.observations[k - 1].photo_id < t.observations[k].photo_id);
    auto it = full.find({t.position_map_m.x(), t.position_map_m.y()});
    if (it == full.end()) continue;
    ++matched;
    std::map<int, Eigen::Vector2d> seen;
    for (const auto& ob : it->second->observations) seen[ob.photo_id] = ob.xy_true_px;
    for (const auto& ob : t.observations) {
      REQUIRE(seen.count(ob.photo_id) == 1);
      CHECK((seen[ob.photo_id] - ob.xy_true_px).norm() < 1e-9);
    }
  }
  const double mean_all = double(all.observations) / all.tie_points.size();
  const double mean_few = double(few.observations) / few.tie_points.size();
  MESSAGE("all views: " << all.tie_points.size() << " tie points, " << mean_all << " views each; mean_views 4: " << few.tie_points.size()
                        << " tie points, " << mean_few << " views each, " << double(twos) / few.tie_points.size()
                        << " with 2 views, " << double(cross_line) / few.tie_points.size() << " across flight lines");
  CHECK(matched == few.tie_points.size());
  CHECK(mean_all > 15);
  // the requested mean, lowered only slightly where fewer photos see a point than drawn
  CHECK(mean_few == doctest::Approx(4.0).epsilon(0.08));
  CHECK(mean_few <= 4.0 + 0.1);
  CHECK(double(twos) / few.tie_points.size() == doctest::Approx(1.0 / 3.0).epsilon(0.15));
  // random subsets link the strips (side overlap), not only consecutive photos of one line
  CHECK(double(cross_line) / few.tie_points.size() > 0.5);
}

TEST_CASE("photo block: mean_views is deterministic in the seed and the thread count") {
  const Scene scene = tracks_forest(50, 9);
  const PhotoBlock a = simulate_photo_block(sylva::exec::seq{}, scene, tracks_block(3.5), 5);
  const PhotoBlock b = simulate_photo_block(sylva::exec::par{2}, scene, tracks_block(3.5), 5);
  const PhotoBlock c = simulate_photo_block(sylva::exec::par{2}, scene, tracks_block(3.5), 6);
  REQUIRE(a.tie_points.size() == b.tie_points.size());
  REQUIRE(a.observations == b.observations);
  for (std::size_t i = 0; i < a.tie_points.size(); ++i) {
    REQUIRE(a.tie_points[i].observations.size() == b.tie_points[i].observations.size());
    for (std::size_t k = 0; k < a.tie_points[i].observations.size(); ++k) {
      CHECK(a.tie_points[i].observations[k].photo_id == b.tie_points[i].observations[k].photo_id);
      CHECK(a.tie_points[i].observations[k].xy_px == b.tie_points[i].observations[k].xy_px);
    }
  }
  CHECK(a.observations != c.observations);
}

TEST_CASE("photo block: mean_views below min_views is an error naming the option") {
  const Scene scene = tracks_forest(30, 1);
  PhotoBlockOptions o = tracks_block(1.5);
  try {
    (void)simulate_photo_block(sylva::exec::seq{}, scene, o, 1);
    FAIL("no error");
  } catch (const sylva::Error& e) {
    CHECK(std::string(e.what()).find("mean_views must be 0 (all views) or >= min_views = 2, got 1.5") != std::string::npos);
  }
}
