#pragma once
/// @file neighbourhood.hpp
/// @brief sylva::features::Neighbourhood — which points form the neighbourhood of a
///        point: k nearest, a sphere, a vertical cylinder, or the k of minimum
///        eigenentropy.

#include "sylva/core/error.hpp"

#include <cmath>
#include <cstddef>
#include <string>

namespace sylva::features {

/// How a point's neighbourhood is chosen.
enum class NeighbourhoodType {
  knn,       ///< the k nearest points (the point itself included)
  radius,    ///< every point within radius_m (a sphere)
  cylinder,  ///< every point within radius_m in x, y (a vertical cylinder of infinite height)
  optimal,   ///< the k in [k_min, k_max] of minimum eigenentropy (Weinmann et al. 2015)
};

/// @brief Neighbourhood definition (see NeighbourhoodType). Build one with the named
///        constructors: `Neighbourhood::knn(20)`, `::radius(0.25)`, `::cylinder(1.0)`,
///        `::optimal(10, 100)`.
struct Neighbourhood {
  NeighbourhoodType type = NeighbourhoodType::knn;
  /// knn: number of points including the query point itself (pgeof, Open3D and
  /// small_gicp count the same way). 10–50 are usual; Weinmann et al. (2015) found the
  /// best fixed k near 20–50 on Oakland/Paris-rue-Madame.
  std::size_t k = 20;
  /// radius / cylinder: radius in m. 0.25 m suits dense ULS/TLS forest clouds
  /// (hundreds of points per m²); use 1–2 m for ALS at 10–20 points per m².
  double radius_m = 0.25;
  /// radius / cylinder: keep only the nearest max_points (0 = all). Bounds the cost in
  /// dense parts (tree stems in TLS).
  std::size_t max_points = 0;
  /// optimal: the k range and step searched. Weinmann et al. (2015, §3.2.4) use
  /// k_min = 10, k_max = 100, Δk = 1.
  std::size_t k_min = 10, k_max = 100, k_step = 1;

  static Neighbourhood knn(std::size_t k) {
    Neighbourhood n;
    n.type = NeighbourhoodType::knn;
    n.k = k;
    return n;
  }
  static Neighbourhood radius(double radius_m, std::size_t max_points = 0) {
    Neighbourhood n;
    n.type = NeighbourhoodType::radius;
    n.radius_m = radius_m;
    n.max_points = max_points;
    return n;
  }
  static Neighbourhood cylinder(double radius_m, std::size_t max_points = 0) {
    Neighbourhood n = radius(radius_m, max_points);
    n.type = NeighbourhoodType::cylinder;
    return n;
  }
  static Neighbourhood optimal(std::size_t k_min = 10, std::size_t k_max = 100, std::size_t k_step = 1) {
    Neighbourhood n;
    n.type = NeighbourhoodType::optimal;
    n.k_min = k_min;
    n.k_max = k_max;
    n.k_step = k_step;
    return n;
  }

  /// Throws sylva::Error when a parameter is out of range (names it).
  void validate() const {
    switch (type) {
      case NeighbourhoodType::knn:
        if (k < 1) fail("features: neighbourhood k must be >= 1 (3 or more for defined eigen features), got ", k);
        break;
      case NeighbourhoodType::radius:
      case NeighbourhoodType::cylinder:
        if (!(radius_m > 0.0) || !std::isfinite(radius_m))
          fail("features: neighbourhood radius must be > 0 m and finite, got ", radius_m);
        break;
      case NeighbourhoodType::optimal:
        if (k_min < 3) fail("features: optimal neighbourhood k_min must be >= 3, got ", k_min);
        if (k_max < k_min) fail("features: optimal neighbourhood k_max (", k_max, ") is below k_min (", k_min, ")");
        if (k_step < 1) fail("features: optimal neighbourhood k_step must be >= 1");
        break;
    }
  }
  /// "knn k=20", "radius r=0.25 m", ... for reports.
  std::string describe() const {
    switch (type) {
      case NeighbourhoodType::knn: return cat("knn k=", k);
      case NeighbourhoodType::radius: return cat("radius r=", radius_m, " m");
      case NeighbourhoodType::cylinder: return cat("cylinder r=", radius_m, " m");
      case NeighbourhoodType::optimal: return cat("optimal k=", k_min, "..", k_max, " step ", k_step);
    }
    return "?";
  }
};

}  // namespace sylva::features
