// sylva-example-requires: opencv
// Lesson 16: SIFT matching of two real photos and what Lowe's ratio test buys.
//
// Two photos of OpenSfM's "berlin" set (../shared/data/opensfm_berlin) are reduced to
// 1200 px, SIFT features are extracted (sfm::extract_sift), and matched with the ratio
// test at several thresholds (sfm::match_descriptors). Each match set is verified with
// sylva's RANSAC fundamental matrix (sfm::verify_matches): the fraction of inliers
// shows how the ratio test trades match count for purity (Lowe 2004 §7.1: 0.8 rejects
// 90 % of false matches and 5 % of correct ones). Finally the relative pose of the
// 0.8 set comes from the 5-point essential matrix (sfm::estimate_relative_pose) with
// OpenSfM's focal length. Skips (exit 0) when the photos are not there.
#include "sylva/sfm/features_opencv.hpp"
#include "sylva/sfm/pose.hpp"
#include "sylva/sfm/two_view.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

int main() {
  using namespace sylva;
  const std::string dir = std::string(SYLVA_EXAMPLE_DATA) + "/opensfm_berlin/images";
  if (!std::filesystem::exists(dir + "/01.jpg") || !std::filesystem::exists(dir + "/02.jpg")) {
    std::printf("skipped: the berlin photos are not in %s\n", dir.c_str());
    return 0;
  }
  sfm::SiftOptions o;
  o.max_dimension_px = 1200;
  o.max_features = 4000;
  const sfm::ImageFeatures a = sfm::extract_sift(dir + "/01.jpg", o), b = sfm::extract_sift(dir + "/02.jpg", o);
  std::printf("01.jpg: %zu SIFT features, 02.jpg: %zu (images %d x %d, SIFT at 1/%.2f)\n", a.xy_px.size(), b.xy_px.size(), a.width_px,
              a.height_px, a.scale);

  std::printf("\n ratio | mutual | putative | F inliers | inlier share\n");
  for (double ratio : {0.6, 0.7, 0.8, 0.9, 1.0}) {
    for (bool mutual : {false, true}) {
      const auto put = sfm::match_descriptors(a.descriptors, b.descriptors, ratio, mutual);
      const auto inl = sfm::verify_matches(a.xy_px, b.xy_px, put, o);
      std::printf("  %.1f  |  %-5s | %8zu | %9zu | %5.1f %%\n", ratio, mutual ? "yes" : "no", put.size(), inl.size(),
                  put.empty() ? 0.0 : 100.0 * static_cast<double>(inl.size()) / static_cast<double>(put.size()));
    }
  }

  // relative pose of the default set (ratio 0.8, mutual) with OpenSfM's focal length
  // (0.86967 x 3264 px) and distortion (k1 0.08851, k2 -0.23244: its perspective model
  // is sylva's Brown radial model)
  sim::PinholeBrown cam = sfm::guess_camera(a.width_px, a.height_px);
  cam.fx_px = cam.fy_px = 0.8696658484855359 * 3264.0;
  cam.k1 = 0.08851464962037196;
  cam.k2 = -0.2324428377906099;
  const auto put = sfm::match_descriptors(a.descriptors, b.descriptors, 0.8, true);
  sfm::Points2 x1, x2;
  for (const auto& m : put) {
    x1.push_back(sfm::normalised(cam, a.xy_px[static_cast<std::size_t>(m[0])]));
    x2.push_back(sfm::normalised(cam, b.xy_px[static_cast<std::size_t>(m[1])]));
  }
  sfm::TwoViewOptions tv;
  tv.ransac.threshold = 2.0 / cam.fx_px;  // 2 px on the Sampson distance
  const auto rp = sfm::estimate_relative_pose(x1, x2, tv);
  std::printf("\nessential matrix (5-point RANSAC): %s\n", rp.message.c_str());
  if (rp.success())
    std::printf("rotation between the photos %.2f deg, baseline direction (%.3f, %.3f, %.3f) in camera 1, median parallax %.2f deg\n",
                Eigen::AngleAxisd(rp.R).angle() * 180.0 / M_PI, rp.t.x(), rp.t.y(), rp.t.z(), rp.median_parallax_deg);
  return 0;
}
