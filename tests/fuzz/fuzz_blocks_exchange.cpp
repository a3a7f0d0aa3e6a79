// libFuzzer target for the image-block readers: the BlocksExchange XML reader
// (io::parse_blocks_exchange, needs pugixml: compiled in when SYLVA_HAVE_PUGIXML is
// defined, i.e. when the target links sylva::ba) and the COLMAP text reader
// (io::parse_colmap_text, dependency-free).
// Byte 0 picks the reader: even = BlocksExchange (if available), odd = COLMAP, whose
// three files are the rest split at the first two NUL bytes.
// Properties checked besides "no crash / leak / UB": whatever reads without
// sylva::Error writes, and reading that back writes the same text again (a fixed
// point; COLMAP: the same model to 1e-9 relative, since the ±0.5 px shift rounds);
// a COLMAP model that converts to BlocksExchange writes as XML.
#include "sylva/io/blocks_exchange.hpp"
#include "sylva/io/colmap.hpp"
#ifdef SYLVA_HAVE_PUGIXML
#include "sylva/io/blocks_exchange_reader.hpp"
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace {
bool near(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }
// a == b up to the rounding of the half-pixel shift
bool same(const sylva::io::ColmapModel& a, const sylva::io::ColmapModel& b) {
  if (a.cameras.size() != b.cameras.size() || a.images.size() != b.images.size() || a.points3d.size() != b.points3d.size())
    return false;
  for (std::size_t i = 0; i < a.cameras.size(); ++i) {
    const auto &x = a.cameras[i], &y = b.cameras[i];
    if (x.camera_id != y.camera_id || x.model != y.model || x.width_px != y.width_px || x.height_px != y.height_px ||
        x.params.size() != y.params.size())
      return false;
    for (std::size_t k = 0; k < x.params.size(); ++k)
      if (!near(x.params[k], y.params[k])) return false;
  }
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    const auto &x = a.images[i], &y = b.images[i];
    if (x.image_id != y.image_id || x.camera_id != y.camera_id || x.name != y.name || x.points2d.size() != y.points2d.size() ||
        x.q_cam_world.coeffs() != y.q_cam_world.coeffs() || x.t_cam_world != y.t_cam_world)
      return false;
    for (std::size_t k = 0; k < x.points2d.size(); ++k)
      if (!near(x.points2d[k].xy_px.x(), y.points2d[k].xy_px.x()) || !near(x.points2d[k].xy_px.y(), y.points2d[k].xy_px.y()) ||
          x.points2d[k].point3d_id != y.points2d[k].point3d_id)
        return false;
  }
  for (std::size_t i = 0; i < a.points3d.size(); ++i) {
    const auto &x = a.points3d[i], &y = b.points3d[i];
    if (x.point3d_id != y.point3d_id || x.xyz != y.xyz || x.rgb != y.rgb || x.error_px != y.error_px ||
        x.track.size() != y.track.size())
      return false;
    for (std::size_t k = 0; k < x.track.size(); ++k)
      if (x.track[k].image_id != y.track[k].image_id || x.track[k].point2d_idx != y.track[k].point2d_idx) return false;
  }
  return true;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
#ifdef SYLVA_HAVE_PUGIXML
  if ((data[0] & 1) == 0) {
    sylva::io::BlocksExchange b;
    std::string w1;
    try {
      b = sylva::io::parse_blocks_exchange(text, "<fuzz>");
      w1 = sylva::io::to_xml(b);
    } catch (const sylva::Error&) {
      return 0;
    }
    const std::string w2 = sylva::io::to_xml(sylva::io::parse_blocks_exchange(w1, "<round-trip>"));
    if (w1 != w2) std::abort();
    return 0;
  }
#endif
  std::string part[3];
  std::size_t k = 0;
  for (char c : text) {
    if (c == '\0' && k < 2) {
      ++k;
      continue;
    }
    part[k] += c;
  }
  sylva::io::ColmapModel m;
  try {
    m = sylva::io::parse_colmap_text(part[0], part[1], part[2]);
  } catch (const sylva::Error&) {
    return 0;
  }
  const auto t1 = sylva::io::colmap_text(m);  // a model that read must write and read back
  if (!same(m, sylva::io::parse_colmap_text(t1[0], t1[1], t1[2]))) std::abort();
  try {
    // may refuse: fisheye models, a point seen twice in one image, ids beyond int,
    // names with characters XML cannot hold
    (void)sylva::io::to_xml(sylva::io::blocks_exchange_from_colmap(m));
  } catch (const sylva::Error&) {
  }
  return 0;
}
