#include "sylva/sim/scene.hpp"

#include <doctest/doctest.h>

#include <cmath>

using namespace sylva::sim;

namespace {
// flat terrain at z = 100 over [-100, 200]²
Terrain flat(double z = 100.0) {
  TerrainOptions o;
  o.extent = sylva::Box2d(Eigen::Vector2d(-100, -100), Eigen::Vector2d(200, 200));
  o.roughness_m = 0.0;
  o.base_height_m = z;
  o.cell_m = 5.0;
  return Terrain::generate(o, 0);
}
Tree make_tree(Species s, CrownShape shape, double x, double y, double h, double r, double len, double stem) {
  Tree t;
  t.species = s;
  t.shape = shape;
  t.base_map_m = Eigen::Vector3d(x, y, 100.0);
  t.height_m = h;
  t.crown_radius_m = r;
  t.crown_length_m = len;
  t.stem_radius_m = stem;
  return t;
}
bool inside(const detail::Primitive& p, const Eigen::Vector3d& q) {
  if (q.z() < p.z0 || q.z() > p.z1) return false;
  const double r2 = (q.x() - p.cx) * (q.x() - p.cx) + (q.y() - p.cy) * (q.y() - p.cy);
  if (p.kind == detail::Primitive::Kind::cone) return r2 <= p.a * p.a * (p.zc - q.z()) * (p.zc - q.z());
  const double dz = (q.z() - p.zc) / p.c;
  return r2 / (p.a * p.a) + dz * dz <= 1.0;
}
}  // namespace

TEST_CASE("scene: cone and spheroid ray intervals match brute-force sampling") {
  detail::Primitive cone;
  cone.kind = detail::Primitive::Kind::cone;
  cone.cx = 1.0;
  cone.cy = -2.0;
  cone.zc = 20.0;
  cone.a = 0.25;
  cone.z0 = 8.0;
  cone.z1 = 20.0;
  detail::Primitive ell;
  ell.kind = detail::Primitive::Kind::ellipsoid;
  ell.cx = -1.0;
  ell.cy = 0.5;
  ell.zc = 12.0;
  ell.a = 3.0;
  ell.c = 5.0;
  ell.z0 = 7.0;
  ell.z1 = 17.0;
  Rng rng(11);
  int nonempty = 0;
  for (const auto* p : {&cone, &ell})
    for (int k = 0; k < 400; ++k) {
      const Eigen::Vector3d o(rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(0, 30));
      // aim at a random point of the bounding box (or nearly vertical)
      const Eigen::Vector3d target(p->cx + rng.uniform(-4, 4), p->cy + rng.uniform(-4, 4), rng.uniform(p->z0, p->z1));
      Eigen::Vector3d d = target - o;
      if (k % 3 == 0) d = Eigen::Vector3d(rng.normal() * 0.05, rng.normal() * 0.05, -1.0);
      d.normalize();
      double t0, t1;
      detail::intersect(*p, o, d, t0, t1);
      double b0 = 1e9, b1 = -1e9;
      for (double t = -40.0; t <= 40.0; t += 0.002)
        if (inside(*p, o + t * d)) {
          b0 = std::min(b0, t);
          b1 = std::max(b1, t);
        }
      if (b0 > b1) {
        CHECK(((t0 > t1) || (t1 - t0) < 0.004));
      } else {
        ++nonempty;
        CHECK(std::fabs(t0 - b0) < 0.003);
        CHECK(std::fabs(t1 - b1) < 0.003);
      }
    }
  CHECK(nonempty > 300);
}

TEST_CASE("scene: interception in a crown follows Beer-Lambert 1 - exp(-lambda * chord)") {
  SceneOptions so;
  so.undergrowth.cover_fraction = 0;
  std::vector<Tree> trees = {make_tree(Species::spruce, CrownShape::cone, 0, 0, 20, 3, 15, 0.0)};
  const Scene scene(flat(), trees, {}, so);
  const double lambda = scene.traits(Species::spruce).extinction_leaf_on_per_m;
  for (double r : {0.5, 1.5, 2.5}) {
    const double chord = 15.0 * (1.0 - r / 3.0);  // vertical path through the cone at radius r
    const int n = 6000;
    int crown = 0, ground = 0;
    for (int k = 0; k < n; ++k) {
      const RayHit h = scene.trace(Eigen::Vector3d(r, 0, 200), Eigen::Vector3d(0, 0, -1), 500.0,
                                   InterceptionKey{9, Stream::uls_interception, static_cast<std::uint64_t>(k), 0});
      if (h.truth == TruthClass::ground) {
        ++ground;
        CHECK(h.point_map_m.z() == doctest::Approx(100.0));
      } else {
        ++crown;
        CHECK(h.tree_id == 1);
      }
    }
    const double expect = 1.0 - std::exp(-lambda * chord);
    const double sd = std::sqrt(expect * (1 - expect) / n);
    CHECK(std::fabs(static_cast<double>(crown) / n - expect) < 4 * sd + 1e-3);
    CHECK(crown + ground == n);
  }
}

TEST_CASE("scene: opaque stems, canopy surface vs inner crown, envelope tops") {
  SceneOptions so;
  so.canopy_surface_depth_m = 0.75;
  std::vector<Tree> trees = {make_tree(Species::birch, CrownShape::ellipsoid, 0, 0, 18, 3, 8, 0.2),
                             make_tree(Species::spruce, CrownShape::cone, 20, 0, 10, 2, 8, 0.1)};
  const Scene scene(flat(), trees, {}, so);
  // envelope tops at the axes are the tree tops
  CHECK(scene.canopy_top_m(0, 0, false) == doctest::Approx(118.0));
  CHECK(scene.canopy_top_m(20, 0, false) == doctest::Approx(110.0));
  CHECK(scene.canopy_height_m(20, 0) == doctest::Approx(10.0));
  CHECK(scene.canopy_height_m(10, 0) == 0.0);
  // spheroid: z = zc + c sqrt(1 - r²/a²) at r = 1.5
  CHECK(scene.canopy_top_m(1.5, 0, false) == doctest::Approx(114.0 + 4.0 * std::sqrt(1 - 0.25)));
  CHECK(std::isinf(scene.canopy_top_m(0, 0, true)));  // leafless birch is skipped on request
  SurfaceSample s = scene.surface(20, 0);
  CHECK(s.truth == TruthClass::canopy_surface);
  CHECK(s.tree_id == 2);
  CHECK(scene.surface(10, 0).truth == TruthClass::ground);
  // a horizontal ray at 102 m hits the birch stem (opaque) at radius 0.2 * (1 - 2/18)
  const RayHit h = scene.trace(Eigen::Vector3d(-10, 0, 102), Eigen::Vector3d(1, 0, 0), 100, InterceptionKey{});
  CHECK(h.truth == TruthClass::stem);
  CHECK(h.tree_id == 1);
  CHECK(h.point_map_m.x() == doctest::Approx(-0.2 * (1.0 - 2.0 / 18.0)).epsilon(1e-6));
  // classes of crown hits obey the depth rule
  int surface = 0, inner = 0;
  for (int k = 0; k < 3000; ++k) {
    const RayHit c = scene.trace(Eigen::Vector3d(0.7, 0.3, 150), Eigen::Vector3d(0, 0, -1), 100,
                                 InterceptionKey{1, Stream::uls_interception, static_cast<std::uint64_t>(k)});
    if (c.truth == TruthClass::canopy_surface || c.truth == TruthClass::inner_crown) {
      const double depth = scene.canopy_top_m(0.7, 0.3, false) - c.point_map_m.z();
      CHECK(depth >= -1e-9);
      CHECK((c.truth == TruthClass::canopy_surface) == (depth <= 0.75));
      (c.truth == TruthClass::canopy_surface ? surface : inner)++;
    }
  }
  CHECK(surface > 100);
  CHECK(inner > 100);
  // occlusion: segment through the spruce crown is blocked, beside it free
  CHECK(scene.occluded(Eigen::Vector3d(20, -10, 105), Eigen::Vector3d(0, 1, 0), 0, 20));
  CHECK(!scene.occluded(Eigen::Vector3d(10, -10, 105), Eigen::Vector3d(0, 1, 0), 0, 20));
}

TEST_CASE("scene: make_scene honours densities, height bounds, spacing and the seed") {
  SceneOptions so;
  so.area = sylva::Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(100, 100));
  so.margin_m = 0;
  so.terrain_margin_m = 20;
  so.layers = {{Species::spruce, 600.0, 17.0, 4.0, 6.0, 26.0, SpatialPattern::poisson_disk, 2.5},
               {Species::birch, 200.0, 14.0, 3.0, 5.0, 22.0, SpatialPattern::clustered}};
  so.undergrowth.cover_fraction = 0.1;
  const Scene a = make_scene(so, 77);
  std::size_t spruce = 0, birch = 0;
  double min_d2 = 1e9;
  for (const Tree& t : a.trees()) {
    CHECK(t.height_m >= (t.species == Species::spruce ? 6.0 : 5.0));
    CHECK(t.height_m <= (t.species == Species::spruce ? 26.0 : 22.0));
    CHECK(t.base_map_m.z() == doctest::Approx(a.terrain().height_m(t.base_map_m.x(), t.base_map_m.y())));
    CHECK(t.crown_length_m <= t.height_m);
    CHECK(a.tree(t.id).id == t.id);
    (t.species == Species::spruce ? spruce : birch)++;
    if (t.species != Species::spruce) continue;
    for (const Tree& u : a.trees())
      if (u.id != t.id && u.species == Species::spruce)
        min_d2 = std::min(min_d2, (u.base_map_m - t.base_map_m).head<2>().squaredNorm());
  }
  CHECK(spruce == 600);
  CHECK(birch == 200);
  CHECK(std::sqrt(min_d2) >= 2.5);
  // shrub footprints cover ~10 % of the ground
  double cover = 0;
  for (const Shrub& s : a.shrubs()) cover += M_PI * s.radius_m * s.radius_m;
  CHECK(cover / 1e4 == doctest::Approx(0.1).epsilon(0.05));
  const Scene b = make_scene(so, 77), c = make_scene(so, 78);
  REQUIRE(b.trees().size() == a.trees().size());
  CHECK(b.trees()[123].base_map_m == a.trees()[123].base_map_m);
  CHECK(b.trees()[123].height_m == a.trees()[123].height_m);
  CHECK(c.trees()[123].base_map_m != a.trees()[123].base_map_m);
}

TEST_CASE("scene: bad input is reported with the field") {
  SceneOptions so;
  so.layers = {{Species::pine, -5.0}};
  CHECK_THROWS_WITH(make_scene(so, 1), doctest::Contains("StandLayer 0 (pine): density_per_ha must be >= 0"));
  so.layers = {{Species::pine, 100.0, 10.0, 1.0, 12.0, 8.0}};
  CHECK_THROWS_WITH(make_scene(so, 1), doctest::Contains("height_max_m must be >= height_min_m"));
  std::vector<Tree> trees = {make_tree(Species::spruce, CrownShape::cone, 0, 0, 10, 2, 12, 0.1)};
  CHECK_THROWS_WITH(Scene(flat(), trees, {}, SceneOptions{}), doctest::Contains("tree 1 needs height > 0"));
  trees = {make_tree(Species::spruce, CrownShape::cone, 0, 0, 10, 2, 8, 0.1)};
  trees[0].id = 5;
  CHECK_THROWS_WITH(Scene(flat(), trees, {}, SceneOptions{}), doctest::Contains("tree 0 has id 5"));
}
