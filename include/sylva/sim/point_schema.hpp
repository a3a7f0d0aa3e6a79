#pragma once
/// @file point_schema.hpp
/// @brief Attribute names and the column layout of the simulated point clouds, and
///        the WKT of the default CRS.

#include "sylva/core/point_cloud.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>

namespace sylva::sim {

/// Names of the truth columns every simulated cloud carries (written to LAS as extra bytes).
namespace attr {
inline constexpr const char* truth_class = "truth_class";  ///< uint8, sim::TruthClass
inline constexpr const char* tree_id = "tree_id";          ///< int32, sim::Tree::id (0: no tree)
}  // namespace attr

/// OGC WKT 1 of a CRS given as "EPSG:3067" (ETRS89 / TM35FIN, the default), else the
/// text unchanged (the LAS writer embeds only WKT).
inline std::string crs_wkt(const std::string& crs) {
  if (crs == "EPSG:3067")
    return "PROJCS[\"ETRS89 / TM35FIN(E,N)\",GEOGCS[\"ETRS89\",DATUM[\"European_Terrestrial_Reference_System_1989\","
           "SPHEROID[\"GRS 1980\",6378137,298.257222101,AUTHORITY[\"EPSG\",\"7019\"]],AUTHORITY[\"EPSG\",\"6258\"]],"
           "PRIMEM[\"Greenwich\",0,AUTHORITY[\"EPSG\",\"8901\"]],UNIT[\"degree\",0.0174532925199433,"
           "AUTHORITY[\"EPSG\",\"9122\"]],AUTHORITY[\"EPSG\",\"4258\"]],PROJECTION[\"Transverse_Mercator\"],"
           "PARAMETER[\"latitude_of_origin\",0],PARAMETER[\"central_meridian\",27],PARAMETER[\"scale_factor\",0.9996],"
           "PARAMETER[\"false_easting\",500000],PARAMETER[\"false_northing\",0],UNIT[\"metre\",1,AUTHORITY[\"EPSG\",\"9001\"]],"
           "AXIS[\"Easting\",EAST],AXIS[\"Northing\",NORTH],AUTHORITY[\"EPSG\",\"3067\"]]";
  return crs;
}

/// An empty cloud with the columns of a simulated scan, in this order: intensity,
/// return_number, number_of_returns, classification, scan_direction_flag,
/// edge_of_flight_line, scan_angle, point_source_id, gps_time, truth_class, tree_id.
/// Origin and CRS as given; LAS scale 1 mm, a fixed creation date (reproducible
/// files), GPS time flagged as adjusted standard GPS time.
inline PointCloud scan_cloud_schema(const Eigen::Vector3d& origin_world_m, const std::string& crs) {
  PointCloud c;
  c.set_origin(origin_world_m);
  c.add<std::uint16_t>(sylva::attr::intensity);
  c.add<std::uint8_t>(sylva::attr::return_number);
  c.add<std::uint8_t>(sylva::attr::number_of_returns);
  c.add<std::uint8_t>(sylva::attr::classification);
  c.add<std::uint8_t>(sylva::attr::scan_direction_flag);
  c.add<std::uint8_t>(sylva::attr::edge_of_flight_line);
  c.add<float>(sylva::attr::scan_angle);
  c.add<std::uint16_t>(sylva::attr::point_source_id);
  c.add<double>(sylva::attr::gps_time);
  c.add<std::uint8_t>(attr::truth_class);
  c.add<std::int32_t>(attr::tree_id);
  c.metadata().crs = crs_wkt(crs);
  c.metadata().scale = Eigen::Vector3d::Constant(0.001);
  c.metadata().las_generating_software = "sylva sim";
  // fixed creation date (reproducible bytes) and GPS time flavour: adjusted standard
  // GPS time (global encoding bit 0), which is what the simulators write
  c.metadata().las_creation_day = 60;
  c.metadata().las_creation_year = 2021;
  c.metadata().las_global_encoding = 1;
  return c;
}

namespace detail {

/// One simulated return before it goes into a cloud (map or scanner frame, m).
struct ReturnRecord {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double gps_time = 0.0;
  float scan_angle = 0.0f;
  std::int32_t tree_id = 0;
  std::uint16_t intensity = 0;
  std::uint16_t source = 0;
  std::uint8_t return_number = 1, number_of_returns = 1, classification = 1, scan_dir = 0, edge = 0, truth = 0;
};

/// Appends records to a cloud made by scan_cloud_schema (same column order).
inline void append_records(PointCloud& c, const std::vector<ReturnRecord>& recs) {
  const std::size_t n0 = c.size();
  c.resize(n0 + recs.size());
  auto& inten = c.get<std::uint16_t>(sylva::attr::intensity);
  auto& rn = c.get<std::uint8_t>(sylva::attr::return_number);
  auto& nr = c.get<std::uint8_t>(sylva::attr::number_of_returns);
  auto& cls = c.get<std::uint8_t>(sylva::attr::classification);
  auto& sd = c.get<std::uint8_t>(sylva::attr::scan_direction_flag);
  auto& edge = c.get<std::uint8_t>(sylva::attr::edge_of_flight_line);
  auto& ang = c.get<float>(sylva::attr::scan_angle);
  auto& src = c.get<std::uint16_t>(sylva::attr::point_source_id);
  auto& gps = c.get<double>(sylva::attr::gps_time);
  auto& truth = c.get<std::uint8_t>(attr::truth_class);
  auto& tree = c.get<std::int32_t>(attr::tree_id);
  double* xyz = c.data();
  for (std::size_t k = 0; k < recs.size(); ++k) {
    const ReturnRecord& r = recs[k];
    const std::size_t i = n0 + k;
    xyz[3 * i] = r.p.x();
    xyz[3 * i + 1] = r.p.y();
    xyz[3 * i + 2] = r.p.z();
    inten[i] = r.intensity;
    rn[i] = r.return_number;
    nr[i] = r.number_of_returns;
    cls[i] = r.classification;
    sd[i] = r.scan_dir;
    edge[i] = r.edge;
    ang[i] = r.scan_angle;
    src[i] = r.source;
    gps[i] = r.gps_time;
    truth[i] = r.truth;
    tree[i] = r.tree_id;
  }
}

}  // namespace detail
}  // namespace sylva::sim
