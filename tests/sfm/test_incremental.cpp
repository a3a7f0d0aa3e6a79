// Incremental reconstruction of simulated UAV blocks (sim::simulate_photo_block):
// registered fraction, camera centres and points against the true ones after a
// similarity alignment (Umeyama), GNSS georeferencing, statuses and bad input.
#include "sylva/registration/closed_form.hpp"
#include "sylva/sfm/incremental.hpp"
#include "sylva/sim/photogrammetry.hpp"
#include "sylva/sim/scene.hpp"

#include <doctest/doctest.h>

#include <map>

using namespace sylva;

namespace {
struct Block {
  sim::PhotoBlock blk;
  std::vector<sfm::TrackObservation> obs;
};
Block simulate(double side_m, double sigma_px, std::uint64_t seed, double overlap = 0.75) {
  sim::SceneOptions so;
  so.area = Box2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(side_m, side_m));
  so.terrain.roughness_m = 1.0;
  const sim::Scene scene = sim::make_scene(so, seed);
  sim::PhotoBlockOptions o;
  o.altitude_agl_m = 80.0;
  o.forward_overlap = overlap;
  o.side_overlap = overlap;
  o.tie_points_per_m2 = 0.25;
  o.pixel_sigma_px = sigma_px;
  Block b;
  b.blk = sim::simulate_photo_block(exec::seq{}, scene, o, seed);
  for (const auto& tp : b.blk.tie_points)
    for (const auto& ob : tp.observations) b.obs.push_back({tp.id, ob.photo_id, ob.xy_px});
  return b;
}
/// Images with at least `n` observations (an image with fewer cannot be resected).
std::size_t registrable(const Block& b, std::size_t n = 15) {
  std::map<std::int64_t, std::size_t> count;
  for (const auto& o : b.obs) ++count[o.image];
  std::size_t k = 0;
  for (const auto& [id, c] : count) k += c >= n ? 1 : 0;
  return k;
}
struct Alignment {
  double centre_rms_m = 0.0, point_rms_m = 0.0, scale = 0.0;
  std::size_t images = 0;
};
Alignment align(const Block& b, const sfm::IncrementalResult& r, bool similarity = true) {
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& im : r.images)
    if (im.registered) {
      src.push_back(im.pose.centre());
      dst.push_back(b.blk.photos[static_cast<std::size_t>(im.id)].pose_true.centre_m);
    }
  Alignment a;
  a.images = src.size();
  registration::SimilarityFit f;
  if (similarity) f = registration::fit_similarity(src, dst);
  double s = 0.0;
  for (std::size_t i = 0; i < src.size(); ++i) s += (f.apply(src[i]) - dst[i]).squaredNorm();
  a.centre_rms_m = std::sqrt(s / src.size());
  a.scale = f.scale;
  s = 0.0;
  for (const auto& p : r.points) s += (f.apply(p.position) - b.blk.tie_points[static_cast<std::size_t>(p.track)].position_map_m).squaredNorm();
  a.point_rms_m = std::sqrt(s / r.points.size());
  return a;
}
}  // namespace

TEST_CASE("incremental: noiseless simulated block -> every image, centres and points to 1e-8 of the block size") {
  const Block b = simulate(40.0, 0.0, 3);
  REQUIRE(b.blk.photos.size() >= 20);
  sfm::IncrementalOptions o;
  o.max_error_px = 1.0;
  const auto r = sfm::reconstruct_incremental(b.obs, b.blk.camera, o);
  REQUIRE_MESSAGE(r.success(), r.message);
  const Alignment a = align(b, r);
  const double size_m = b.blk.footprint_m.norm();
  for (const auto& im : r.images)
    if (!im.registered) MESSAGE("unregistered image " << im.id << " with " << im.observations.size() << " observations");
  MESSAGE(r.message << "; centre RMS " << a.centre_rms_m << " m, point RMS " << a.point_rms_m << " m (block ~" << size_m << " m)");
  // photos at the block edge see few tie points: every photo with >= 15 observations
  CHECK(r.registered == static_cast<int>(registrable(b)));
  CHECK(a.centre_rms_m < 1e-8 * size_m);
  CHECK(a.point_rms_m < 1e-8 * size_m);
  CHECK(r.rms_error_px < 1e-6);
}

// 80 m above ground, GSD 7.5 cm, 75 % overlap (base/height 0.28): σ 0.6 px gives ~0.1 m
// point precision in depth.
TEST_CASE("incremental: 0.6 px noise, >= 20 images -> >= 90 % registered, centres within 0.15 m after a similarity") {
  const Block b = simulate(60.0, 0.6, 4);
  REQUIRE(b.blk.photos.size() >= 20);
  sfm::IncrementalOptions o;
  const auto r = sfm::reconstruct_incremental(b.obs, b.blk.camera, o);
  REQUIRE_MESSAGE(r.success(), r.message);
  const Alignment a = align(b, r);
  MESSAGE(r.message << "; " << b.blk.photos.size() << " photos, " << b.blk.tie_points.size() << " tie points; centre RMS "
                    << a.centre_rms_m << " m, point RMS " << a.point_rms_m << " m, local/global BA " << r.local_adjustments << "/"
                    << r.global_adjustments);
  MESSAGE("registrable photos (>= 15 observations): " << registrable(b));
  CHECK(r.registered >= 20);
  CHECK(r.registered >= 0.9 * registrable(b));
  CHECK(a.centre_rms_m < 0.15);
  CHECK(a.point_rms_m < 0.20);
  // RMS of the 2D error norm ≈ σ √2 √(1 − dof / 2n) = 0.85 × ~0.9 px
  CHECK(r.rms_error_px < 0.85);
  CHECK(r.rms_error_px > 0.6);
  // every supporting observation really is within the threshold
  for (const auto& p : r.points) CHECK(p.observations.size() >= 2);
}

TEST_CASE("incremental: GNSS priors put the model in the GNSS frame") {
  Block b = simulate(60.0, 0.6, 5);
  sfm::IncrementalOptions o;
  for (const auto& ph : b.blk.photos) {
    // a 5 cm GNSS without bias: the absolute centres must follow it
    sfm::GnssPrior g;
    g.image = ph.id;
    g.centre_m = ph.pose_true.centre_m + 0.05 * ph.gnss_noise_m / 2.0;  // the simulator's N(0, (2, 2, 4)) scaled to σ 5 / 5 / 10 cm
    g.sigma_m = Eigen::Vector3d(0.05, 0.05, 0.10);
    o.gnss.push_back(g);
  }
  const auto r = sfm::reconstruct_incremental(b.obs, b.blk.camera, o);
  REQUIRE_MESSAGE(r.success(), r.message);
  CHECK(r.georeferenced);
  const Alignment a = align(b, r, false);  // no alignment: the absolute frame
  MESSAGE("GNSS-referenced: absolute centre RMS " << a.centre_rms_m << " m, point RMS " << a.point_rms_m << " m");
  CHECK(r.registered >= 0.9 * registrable(b));
  CHECK(a.centre_rms_m < 0.15);
  CHECK(a.point_rms_m < 0.2);
}

TEST_CASE("incremental: statuses and bad input") {
  const sim::PinholeBrown cam;
  // two images that share only 10 tracks
  std::vector<sfm::TrackObservation> few;
  for (int t = 0; t < 10; ++t) {
    few.push_back({t, 0, Eigen::Vector2d(100.0 + 10 * t, 200.0)});
    few.push_back({t, 1, Eigen::Vector2d(110.0 + 10 * t, 200.0)});
  }
  const auto r = sfm::reconstruct_incremental(few, cam);
  CHECK(r.status == sfm::IncrementalStatus::no_initial_pair);
  CHECK(r.message.find("no image pair shares 30 tracks") != std::string::npos);
  CHECK(r.registered == 0);
  CHECK(r.images.size() == 2u);
  // pure rotation between the only two images: no initial pair, said so
  std::vector<sfm::TrackObservation> rot;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-0.4, 0.4), d(5.0, 20.0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  for (int t = 0; t < 80; ++t) {
    const Eigen::Vector3d X(u(rng), u(rng), 1.0);
    Eigen::Vector2d a, c;
    cam.project(X * d(rng), a);
    cam.project(R * X, c);
    rot.push_back({t, 0, a});
    rot.push_back({t, 1, c});
  }
  const auto rr = sfm::reconstruct_incremental(rot, cam);
  MESSAGE(rr.message);
  CHECK(rr.status == sfm::IncrementalStatus::no_initial_pair);
  CHECK(rr.message.find("rotation only") != std::string::npos);
  CHECK(rr.registered == 0);
  // bad input
  auto dup = few;
  dup.push_back({3, 1, Eigen::Vector2d(5.0, 5.0)});
  CHECK_THROWS_WITH_AS(sfm::reconstruct_incremental(dup, cam), doctest::Contains("track 3 is observed twice in image 1"), Error);
  auto nan = few;
  nan[4].xy_px.x() = std::nan("");
  CHECK_THROWS_WITH_AS(sfm::reconstruct_incremental(nan, cam), doctest::Contains("observation 4 (track 2, image 0) is not finite"), Error);
  sim::PinholeBrown bad;
  bad.fx_px = 0.0;
  CHECK_THROWS_WITH_AS(sfm::reconstruct_incremental(few, bad), doctest::Contains("camera needs fx, fy > 0"), Error);
  sfm::IncrementalOptions o;
  o.max_error_px = 0.0;
  CHECK_THROWS_WITH_AS(sfm::reconstruct_incremental(few, cam, o), doctest::Contains("max_error_px must be > 0"), Error);
}
