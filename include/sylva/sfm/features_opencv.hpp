#pragma once
/// @file features_opencv.hpp
/// @brief The SIFT feature policy of the structure from motion (component sylva::opencv):
///        image folder → SIFT keypoints → ratio-test + mutual matching → geometric
///        verification with sylva's own RANSAC fundamental matrix (sfm/two_view.hpp) →
///        tracks by union–find (sfm/detail/opencv_tracks.hpp) → the
///        std::vector<sfm::TrackObservation> that sfm::reconstruct_incremental takes.
///        Only this header (and programs that include it) need OpenCV; the sylva core
///        has no OpenCV dependency.
///
/// Pipeline (sfm::sift_tracks):
/// 1. Images: the files of a folder with a raster extension (.jpg .jpeg .png .tif .tiff
///    .bmp, any case), sorted by name; image id = index in that order. Each is read as
///    8-bit grey (cv::imread, IMREAD_GRAYSCALE | IMREAD_IGNORE_ORIENTATION: the stored
///    pixel grid, EXIF orientation is NOT applied — as COLMAP does) and, when its larger
///    side exceeds `max_dimension_px`, reduced by area averaging (cv::INTER_AREA).
/// 2. SIFT (Lowe 2004, "Distinctive image features from scale-invariant keypoints",
///    IJCV 60(2)), cv::SIFT with its default parameters (3 layers per octave, contrast
///    threshold 0.04, edge threshold 10, σ 1.6) and at most `max_features` keypoints.
/// 3. Matching: brute-force L2 nearest and second-nearest neighbour; Lowe's ratio test
///    d₁ < ratio · d₂ (Lowe 2004 §7.1, 0.8 rejects 90 % of false matches and 5 % of
///    correct ones), and a mutual (cross) check: the match must also be the nearest
///    neighbour in the other direction.
/// 4. Verification: RANSAC over the 7-point fundamental matrix with the 8-point LO refit
///    and MSAC scoring (sfm::ransac + sfm::FundamentalEstimator), Sampson distance ≤
///    `max_error_px` in full-resolution pixels; pairs with fewer than `min_pair_inliers`
///    inliers are dropped. F (not E) because the camera may be unknown at this stage; a
///    planar scene still verifies (its homography inliers satisfy an F too).
/// 5. Tracks: the connected components of the verified matches (union–find); components
///    with two features of one image are dropped (tracks_from_matches).
///
/// Pixel convention. sylva's pixels have the origin at the centre of the top-left pixel
/// (x right, y down). OpenCV uses the same convention for keypoint positions and for
/// cv::resize (pixel i of a size-n image covers [i − ½, i + ½]); so a position x′ in an
/// image reduced by s = n/n′ is x = s (x′ + ½) − ½ in the original. One exception,
/// measured here and corrected: OpenCV ≤ 4.7's SIFT doubles the image first
/// (firstOctave = −1) with cv::resize(INTER_LINEAR), whose output pixel j lies at input
/// position j/2 − ¼, but it maps keypoints back by x = j/2: its positions are ¼ pixel too
/// far right and down. The test (tests/sfm_opencv) measures this by mirroring an image
/// (x + x_mirrored = width − 1 for an unbiased detector) and `sift_offset_px` (default
/// −0.25) removes it. OpenCV 4.8 added SIFT's `enable_precise_upscale` for the same fix.
///
/// Thread-safety: the functions are reentrant; OpenCV parallelises SIFT and the matcher
/// internally (cv::setNumThreads, a process-wide setting, controls it).
/// Complexity: matching is O(F² · 128) per pair for F features (brute force), over all
/// n(n − 1)/2 pairs (exhaustive) or n · window pairs (sequential).

#include "sylva/core/error.hpp"
#include "sylva/sfm/detail/opencv_tracks.hpp"
#include "sylva/sfm/ransac.hpp"
#include "sylva/sfm/track.hpp"
#include "sylva/sfm/two_view.hpp"
#include "sylva/sim/camera.hpp"

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace sylva::sfm {

/// Options of the SIFT feature policy (see file).
struct SiftOptions {
  /// Images whose larger side exceeds this are reduced to it before SIFT, pixels;
  /// 0 = never. Positions are mapped back to the full image.
  int max_dimension_px = 2000;
  /// Keypoints per image at most (the strongest by DoG response); 0 = all.
  int max_features = 8000;
  /// Lowe's ratio d₁/d₂ accepted below this (0 < ratio ≤ 1).
  double ratio = 0.8;
  /// Keep only mutual nearest neighbours.
  bool mutual = true;
  /// 0: match every pair (exhaustive); k > 0: image i with i + 1 … i + k only (a sequence).
  int sequential_window = 0;
  /// RANSAC inlier threshold on the Sampson distance of F, full-resolution pixels.
  double max_error_px = 4.0;
  /// Verified pairs need at least this many inliers (≥ 8).
  int min_pair_inliers = 15;
  /// RANSAC confidence and sample limit (sfm::RansacOptions).
  double confidence = 0.999;
  int max_iterations = 10000;
  /// RANSAC seed (equal seeds, equal tracks).
  std::uint64_t seed = 1;
  /// Added to OpenCV's keypoint coordinates (in the image SIFT ran on) to put them in
  /// sylva's convention; −0.25 for OpenCV < 4.8 (see file). Pixels.
  double sift_offset_px = -0.25;
};

/// SIFT features of one image.
struct ImageFeatures {
  std::string path;              ///< the file read
  int width_px = 0, height_px = 0;  ///< of the full image
  double scale = 1.0;            ///< full size / size SIFT ran on (≥ 1)
  std::vector<Eigen::Vector2d> xy_px;  ///< full-image pixels, sylva convention
  cv::Mat descriptors;           ///< one CV_32F row of 128 per feature
};

/// One attempted image pair.
struct PairVerification {
  int image1 = 0, image2 = 0;
  std::size_t putative = 0;      ///< matches after ratio test and mutual check
  std::size_t inliers = 0;       ///< RANSAC inliers (0 when it failed)
  bool verified = false;         ///< inliers ≥ min_pair_inliers
};

/// Result of sift_tracks.
struct FeatureTracks {
  std::vector<std::string> image_paths;  ///< image id = index
  std::vector<std::string> image_names;  ///< file names (no folder), image id = index
  std::vector<Eigen::Vector2i> image_size_px;  ///< (width, height) of each full image
  std::vector<std::size_t> features;     ///< SIFT keypoints per image
  std::vector<PairVerification> pairs;   ///< every attempted pair
  std::vector<TrackObservation> observations;  ///< the tracks (image ids = indices)
  std::size_t tracks = 0;
  std::size_t conflicting_tracks = 0;    ///< dropped: two features of one image
  double extract_seconds = 0.0, match_seconds = 0.0;
  /// Pairs that passed verification.
  std::size_t verified_pairs() const {
    return static_cast<std::size_t>(std::count_if(pairs.begin(), pairs.end(), [](const PairVerification& p) { return p.verified; }));
  }
};

namespace detail {
inline void check_sift(const SiftOptions& o) {
  if (o.max_dimension_px < 0) fail("SiftOptions: max_dimension_px must be >= 0, got ", o.max_dimension_px);
  if (o.max_features < 0) fail("SiftOptions: max_features must be >= 0, got ", o.max_features);
  if (!(o.ratio > 0.0 && o.ratio <= 1.0)) fail("SiftOptions: ratio must be in (0, 1], got ", o.ratio);
  if (o.sequential_window < 0) fail("SiftOptions: sequential_window must be >= 0, got ", o.sequential_window);
  if (!(o.max_error_px > 0.0)) fail("SiftOptions: max_error_px must be > 0, got ", o.max_error_px);
  if (o.min_pair_inliers < 8) fail("SiftOptions: min_pair_inliers must be >= 8, got ", o.min_pair_inliers);
  if (!std::isfinite(o.sift_offset_px)) fail("SiftOptions: sift_offset_px must be finite");
}
inline bool is_image_name(const std::string& name) {
  const auto dot = name.rfind('.');
  if (dot == std::string::npos) return false;
  std::string e = name.substr(dot + 1);
  for (auto& ch : e) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return e == "jpg" || e == "jpeg" || e == "png" || e == "tif" || e == "tiff" || e == "bmp";
}
}  // namespace detail

/// @brief The image files of a folder (see file, step 1), sorted by name.
/// @param dir a folder. @return full paths.
/// @throws sylva::Error (`list_images:`) when `dir` is not a readable folder.
inline std::vector<std::string> list_images(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail("list_images: '", dir, "' is not a folder (missing or not a directory)");
  std::vector<std::string> out;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    if (detail::is_image_name(it->path().filename().string())) out.push_back(it->path().string());
  }
  if (ec) fail("list_images: cannot list '", dir, "': ", ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

/// @brief SIFT keypoints and descriptors of one image (see file, steps 1–2).
/// @param path an image file; @param o options (max_dimension_px, max_features, sift_offset_px).
/// @return the features in full-image pixels (sylva convention).
/// @throws sylva::Error (`extract_sift:`) naming the file when it cannot be read as an
///         image, or is smaller than 16 × 16 pixels; for invalid options.
inline ImageFeatures extract_sift(const std::string& path, const SiftOptions& o = {}) {
  detail::check_sift(o);
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    fail("extract_sift: cannot read image '", path, "': ", e.what());
  }
  if (img.empty()) fail("extract_sift: cannot read image '", path, "' (missing, not an image, or a format OpenCV cannot decode)");
  if (img.cols < 16 || img.rows < 16) fail("extract_sift: image '", path, "' is ", img.cols, " x ", img.rows, " pixels, needs at least 16 x 16");
  ImageFeatures f;
  f.path = path;
  f.width_px = img.cols;
  f.height_px = img.rows;
  cv::Mat work = img;
  double sx = 1.0, sy = 1.0;
  const int big = std::max(img.cols, img.rows);
  if (o.max_dimension_px > 0 && big > o.max_dimension_px) {
    const double s = static_cast<double>(o.max_dimension_px) / big;
    const int w = std::max(1, static_cast<int>(std::lround(img.cols * s)));
    const int h = std::max(1, static_cast<int>(std::lround(img.rows * s)));
    cv::resize(img, work, cv::Size(w, h), 0.0, 0.0, cv::INTER_AREA);
    sx = static_cast<double>(img.cols) / w;
    sy = static_cast<double>(img.rows) / h;
  }
  f.scale = std::max(sx, sy);
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(o.max_features);
  std::vector<cv::KeyPoint> kp;
  sift->detectAndCompute(work, cv::noArray(), kp, f.descriptors);
  f.xy_px.reserve(kp.size());
  for (const auto& k : kp) {
    const double x = k.pt.x + o.sift_offset_px, y = k.pt.y + o.sift_offset_px;
    f.xy_px.emplace_back(sx * (x + 0.5) - 0.5, sy * (y + 0.5) - 0.5);
  }
  return f;
}

/// @brief Putative matches of two descriptor sets: nearest neighbour with Lowe's ratio
///        test and (optionally) the mutual check (see file, step 3).
/// @param d1, d2 CV_32F descriptor rows; @param ratio d₁/d₂ limit; @param mutual cross check.
/// @return (row in d1, row in d2) pairs, ascending in the first index.
/// @throws sylva::Error for descriptors of different widths or types.
inline std::vector<std::array<int, 2>> match_descriptors(const cv::Mat& d1, const cv::Mat& d2, double ratio = 0.8, bool mutual = true) {
  std::vector<std::array<int, 2>> out;
  if (d1.rows < 2 || d2.rows < 2) return out;
  if (d1.cols != d2.cols || d1.type() != d2.type())
    fail("match_descriptors: descriptors differ (", d1.cols, " vs ", d2.cols, " columns, types ", d1.type(), " vs ", d2.type(), ")");
  cv::BFMatcher bf(cv::NORM_L2, false);
  std::vector<std::vector<cv::DMatch>> fwd;
  bf.knnMatch(d1, d2, fwd, 2);
  std::vector<int> back;
  if (mutual) {
    std::vector<std::vector<cv::DMatch>> rev;
    bf.knnMatch(d2, d1, rev, 1);
    back.assign(static_cast<std::size_t>(d2.rows), -1);
    for (const auto& m : rev)
      if (!m.empty()) back[static_cast<std::size_t>(m[0].queryIdx)] = m[0].trainIdx;
  }
  for (const auto& m : fwd) {
    if (m.size() < 2) continue;
    if (!(m[0].distance < ratio * m[1].distance)) continue;
    if (mutual && back[static_cast<std::size_t>(m[0].trainIdx)] != m[0].queryIdx) continue;
    out.push_back({m[0].queryIdx, m[0].trainIdx});
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// @brief Geometric verification of putative matches (see file, step 4).
/// @param x1, x2 the features of the two images (full-image pixels);
/// @param putative (index in x1, index in x2) matches; @param o max_error_px,
///        confidence, max_iterations, seed.
/// @return the inlier matches (empty when RANSAC found no F with 8 or more inliers).
/// @throws sylva::Error for a match index out of range.
inline std::vector<std::array<int, 2>> verify_matches(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                                                      const std::vector<std::array<int, 2>>& putative, const SiftOptions& o = {}) {
  std::vector<std::array<int, 2>> out;
  if (putative.size() < 8) return out;
  Points2 a, b;
  a.reserve(putative.size());
  b.reserve(putative.size());
  for (const auto& m : putative) {
    if (m[0] < 0 || static_cast<std::size_t>(m[0]) >= x1.size() || m[1] < 0 || static_cast<std::size_t>(m[1]) >= x2.size())
      fail("verify_matches: match (", m[0], ", ", m[1], ") outside the ", x1.size(), " and ", x2.size(), " features");
    a.push_back(x1[static_cast<std::size_t>(m[0])]);
    b.push_back(x2[static_cast<std::size_t>(m[1])]);
  }
  RansacOptions ro;
  ro.threshold = o.max_error_px;
  ro.confidence = o.confidence;
  ro.max_iterations = o.max_iterations;
  ro.min_iterations = std::min(ro.min_iterations, ro.max_iterations);
  ro.seed = o.seed;
  const FundamentalEstimator est{a, b, 7};
  const auto r = ransac(est, ro);
  if (!r.success() || r.inliers.size() < 8) return out;
  out.reserve(r.inliers.size());
  for (int i : r.inliers) out.push_back(putative[static_cast<std::size_t>(i)]);
  return out;
}

/// @brief Feature tracks of a set of images with SIFT (the whole pipeline, see file).
/// @param image_paths ≥ 2 image files; image id = index. @param o options.
/// @return tracks in sylva's pixel convention, per-image and per-pair statistics.
/// @throws sylva::Error naming the file for an unreadable image; for fewer than two
///         images; for invalid options.
/// Complexity: see file. Thread-safety: reentrant.
inline FeatureTracks sift_tracks(const std::vector<std::string>& image_paths, const SiftOptions& o = {}) {
  detail::check_sift(o);
  if (image_paths.size() < 2) fail("sift_tracks: ", image_paths.size(), " image(s), structure from motion needs at least 2");
  FeatureTracks out;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ImageFeatures> feats;
  feats.reserve(image_paths.size());
  for (const auto& p : image_paths) {
    feats.push_back(extract_sift(p, o));
    out.image_paths.push_back(p);
    out.image_names.push_back(std::filesystem::path(p).filename().string());
    out.image_size_px.emplace_back(feats.back().width_px, feats.back().height_px);
    out.features.push_back(feats.back().xy_px.size());
  }
  const auto t1 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(feats.size());
  std::vector<PairMatches> verified;
  for (int i = 0; i < n; ++i) {
    const int last = o.sequential_window > 0 ? std::min(n - 1, i + o.sequential_window) : n - 1;
    for (int j = i + 1; j <= last; ++j) {
      PairVerification pv;
      pv.image1 = i;
      pv.image2 = j;
      const auto put = match_descriptors(feats[static_cast<std::size_t>(i)].descriptors, feats[static_cast<std::size_t>(j)].descriptors,
                                         o.ratio, o.mutual);
      pv.putative = put.size();
      auto inl = verify_matches(feats[static_cast<std::size_t>(i)].xy_px, feats[static_cast<std::size_t>(j)].xy_px, put, o);
      pv.inliers = inl.size();
      pv.verified = static_cast<int>(inl.size()) >= o.min_pair_inliers;
      if (pv.verified) verified.push_back({i, j, std::move(inl)});
      out.pairs.push_back(pv);
    }
  }
  std::vector<std::vector<Eigen::Vector2d>> xy;
  xy.reserve(feats.size());
  for (auto& f : feats) xy.push_back(std::move(f.xy_px));
  TrackBuild tb = tracks_from_matches(xy, verified);
  out.observations = std::move(tb.observations);
  out.tracks = tb.tracks;
  out.conflicting_tracks = tb.conflicting_tracks;
  const auto t2 = std::chrono::steady_clock::now();
  out.extract_seconds = std::chrono::duration<double>(t1 - t0).count();
  out.match_seconds = std::chrono::duration<double>(t2 - t1).count();
  return out;
}

/// @brief Feature tracks of the images in a folder (list_images, then sift_tracks).
/// @throws sylva::Error naming the folder when it is missing or holds fewer than two
///         images, or naming the file that cannot be read.
inline FeatureTracks sift_tracks(const std::string& image_dir, const SiftOptions& o) {
  const auto paths = list_images(image_dir);
  if (paths.size() < 2)
    fail("sift_tracks: folder '", image_dir, "' holds ", paths.size(), " image(s) (.jpg .jpeg .png .tif .tiff .bmp), needs at least 2");
  return sift_tracks(paths, o);
}

/// @brief A first guess of an unknown camera: focal length 1.2 × the larger image side
///        (a ~45° horizontal field of view for landscape frames — the usual default of
///        incremental SfM, e.g. COLMAP's), principal point at the image centre, no
///        distortion. Refine it in the bundle adjustment (IncrementalOptions::refine_intrinsics).
/// @param width_px, height_px image size (≥ 2). @throws sylva::Error for a smaller size.
inline sim::PinholeBrown guess_camera(int width_px, int height_px) {
  if (width_px < 2 || height_px < 2) fail("guess_camera: image must be at least 2 x 2 pixels, got ", width_px, " x ", height_px);
  sim::PinholeBrown c;
  c.width_px = width_px;
  c.height_px = height_px;
  c.fx_px = c.fy_px = 1.2 * std::max(width_px, height_px);
  c.cx_px = 0.5 * (width_px - 1);
  c.cy_px = 0.5 * (height_px - 1);
  c.k1 = c.k2 = c.k3 = c.p1 = c.p2 = 0.0;
  return c;
}

}  // namespace sylva::sfm
