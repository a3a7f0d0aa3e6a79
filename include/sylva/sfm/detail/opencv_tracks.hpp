#pragma once
/// @file detail/opencv_tracks.hpp
/// @brief sfm::tracks_from_matches: feature tracks as the connected components of the
///        verified pairwise matches (union–find), the last step of the SIFT feature
///        policy (sfm/features_opencv.hpp). This header itself has NO OpenCV dependency
///        (it lives beside the policy it serves); it can build tracks from any matcher.
///
/// A track is a set of (image, feature) nodes joined by matches. A component that holds
/// two different features of the same image is inconsistent (a wrong match somewhere
/// along the chain) and is dropped whole, as in Moulon & Monasse (2012), "Unordered
/// feature tracking made fast and easy", CVMP; components of fewer than two images
/// cannot occur (every match joins two images).
/// Union–find with path halving and union by size: Tarjan (1975), "Efficiency of a good
/// but not linear set union algorithm", J. ACM 22(2) — O(m α(n)) for m matches.
/// Thread-safety: pure function.

#include "sylva/core/error.hpp"
#include "sylva/sfm/track.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <vector>

namespace sylva::sfm {

/// Matches of one image pair that passed geometric verification.
struct PairMatches {
  int image1 = 0, image2 = 0;                   ///< image indices (image1 ≠ image2)
  std::vector<std::array<int, 2>> matches;      ///< (feature in image1, feature in image2)
};

/// Result of tracks_from_matches.
struct TrackBuild {
  /// One observation per (track, image), grouped by track (track ids 0, 1, … in the
  /// order of each track's first node: image index, then feature index), images
  /// ascending within a track; image ids = image indices.
  std::vector<TrackObservation> observations;
  std::size_t tracks = 0;               ///< tracks kept
  std::size_t conflicting_tracks = 0;   ///< components dropped: two features of one image
};

/// @brief Tracks from pairwise matches by union–find (see file).
/// @param features_xy_px features_xy_px[i][f] = pixel position of feature f of image i
///        (sylva convention: origin at the centre of the top-left pixel, x right, y down).
/// @param pairs verified matches; a pair listed twice, or a match repeated, is harmless.
/// @return the observations of the consistent tracks (≥ 2 images each).
/// @throws sylva::Error (`tracks_from_matches:`) for an image index or a feature index
///         out of range, or a pair of an image with itself.
/// Complexity: O(F + M α(F)) for F features and M matches, plus a sort of the kept nodes.
inline TrackBuild tracks_from_matches(const std::vector<std::vector<Eigen::Vector2d>>& features_xy_px,
                                      const std::vector<PairMatches>& pairs) {
  const std::size_t n_img = features_xy_px.size();
  std::vector<std::size_t> offset(n_img + 1, 0);
  for (std::size_t i = 0; i < n_img; ++i) offset[i + 1] = offset[i] + features_xy_px[i].size();
  const std::size_t n = offset[n_img];
  std::vector<std::size_t> parent(n), size(n, 1);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto find = [&](std::size_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];  // path halving
      x = parent[x];
    }
    return x;
  };
  std::vector<char> used(n, 0);
  for (const auto& p : pairs) {
    if (p.image1 < 0 || p.image2 < 0 || static_cast<std::size_t>(p.image1) >= n_img || static_cast<std::size_t>(p.image2) >= n_img)
      fail("tracks_from_matches: pair (", p.image1, ", ", p.image2, ") names an image outside [0, ", n_img, ")");
    if (p.image1 == p.image2) fail("tracks_from_matches: pair (", p.image1, ", ", p.image2, ") matches an image with itself");
    const std::size_t i = static_cast<std::size_t>(p.image1), j = static_cast<std::size_t>(p.image2);
    for (const auto& m : p.matches) {
      if (m[0] < 0 || static_cast<std::size_t>(m[0]) >= features_xy_px[i].size() || m[1] < 0 ||
          static_cast<std::size_t>(m[1]) >= features_xy_px[j].size())
        fail("tracks_from_matches: match (", m[0], ", ", m[1], ") of pair (", i, ", ", j, ") is outside the ", features_xy_px[i].size(),
             " and ", features_xy_px[j].size(), " features of the two images");
      const std::size_t a = offset[i] + static_cast<std::size_t>(m[0]), b = offset[j] + static_cast<std::size_t>(m[1]);
      used[a] = used[b] = 1;
      std::size_t ra = find(a), rb = find(b);
      if (ra == rb) continue;
      if (size[ra] < size[rb]) std::swap(ra, rb);
      parent[rb] = ra;
      size[ra] += size[rb];
    }
  }
  // nodes by (root, node): nodes are numbered image-major, so within a component they
  // come ordered by image, then feature
  std::vector<std::size_t> nodes;
  for (std::size_t x = 0; x < n; ++x)
    if (used[x]) nodes.push_back(x);
  std::vector<std::size_t> root(n, 0);
  for (std::size_t x : nodes) root[x] = find(x);
  // components in the order of their smallest node
  std::vector<std::size_t> first(n, n);
  for (std::size_t x : nodes) first[root[x]] = std::min(first[root[x]], x);
  std::stable_sort(nodes.begin(), nodes.end(), [&](std::size_t a, std::size_t b) {
    const std::size_t fa = first[root[a]], fb = first[root[b]];
    return fa != fb ? fa < fb : a < b;
  });
  auto image_of = [&](std::size_t x) {
    return static_cast<std::size_t>(std::upper_bound(offset.begin(), offset.end(), x) - offset.begin()) - 1;
  };
  TrackBuild out;
  std::int64_t next = 0;
  for (std::size_t s = 0; s < nodes.size();) {
    std::size_t e = s;
    while (e < nodes.size() && root[nodes[e]] == root[nodes[s]]) ++e;
    bool ok = e - s >= 2;
    for (std::size_t k = s + 1; k < e && ok; ++k) ok = image_of(nodes[k]) != image_of(nodes[k - 1]);
    if (ok) {
      for (std::size_t k = s; k < e; ++k) {
        const std::size_t im = image_of(nodes[k]);
        out.observations.push_back({next, static_cast<std::int64_t>(im), features_xy_px[im][nodes[k] - offset[im]]});
      }
      ++next;
    } else {
      ++out.conflicting_tracks;
    }
    s = e;
  }
  out.tracks = static_cast<std::size_t>(next);
  return out;
}

}  // namespace sylva::sfm
