#pragma once
/// @file track.hpp
/// @brief sfm::TrackObservation: one image measurement of a feature track, the input
///        of the incremental reconstruction (sfm/incremental.hpp) and of OBS.csv
///        (sfm/tracks_io.hpp). Plain data, thread-safe.

#include <Eigen/Core>

#include <cstdint>

namespace sylva::sfm {

/// One image measurement of a track (a feature matched across images).
struct TrackObservation {
  std::int64_t track = 0;  ///< track id (any integer)
  std::int64_t image = 0;  ///< image id (any integer)
  Eigen::Vector2d xy_px = Eigen::Vector2d::Zero();  ///< pixels, origin at the centre of the top-left pixel, x right, y down
};

}  // namespace sylva::sfm
