#pragma once
/// @file svg_displacement.hpp
/// @brief ba::svg_displacement_field: the horizontal camera displacement field of an
///        adjustment as an SVG quiver plot (one arrow per photo, from its centre after
///        the initial alignment, scaled, coloured by length).

#include "sylva/core/error.hpp"
#include "sylva/report/svg.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace sylva::ba {

/// @brief SVG text of a quiver plot.
/// @param origins_m arrow tails (x, y, any z), m; @param vectors_m displacements, m
///        (x, y used); @param title plot title.
/// @return SVG document; arrows are scaled so the longest spans 8 % of the plot width,
///         the legend states the scale; colour runs blue (short) → red (longest).
/// @throws sylva::Error when the two lists differ in length or are empty.
inline std::string svg_displacement_field(const std::vector<Eigen::Vector3d>& origins_m, const std::vector<Eigen::Vector3d>& vectors_m,
                                          const std::string& title) {
  using report::detail::num;
  if (origins_m.size() != vectors_m.size() || origins_m.empty())
    fail("svg_displacement_field: needs as many vectors as origins (got ", origins_m.size(), " and ", vectors_m.size(), "), at least one");
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300, lmax = 0.0;
  for (std::size_t i = 0; i < origins_m.size(); ++i) {
    x0 = std::min(x0, origins_m[i].x()), x1 = std::max(x1, origins_m[i].x());
    y0 = std::min(y0, origins_m[i].y()), y1 = std::max(y1, origins_m[i].y());
    lmax = std::max(lmax, vectors_m[i].head<2>().norm());
  }
  const double W = 720, H = 620, left = 60, top = 50, pw = 600, ph = 520;
  const double span = std::max({x1 - x0, y1 - y0, 1e-9});
  const double s = std::min(pw, ph) / span;
  const double arrow = lmax > 0.0 ? 0.08 * pw / lmax : 0.0;  // px per m of displacement
  auto X = [&](double x) { return left + (x - x0) * s; };
  auto Y = [&](double y) { return top + ph - (y - y0) * s; };
  std::string o = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(W, 0) + "\" height=\"" + num(H, 0) + "\" viewBox=\"0 0 " +
                  num(W, 0) + " " + num(H, 0) + "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o += "<text x=\"" + num(W / 2, 0) + "\" y=\"24\" text-anchor=\"middle\" font-family=\"sans-serif\" font-size=\"16\">" +
       report::detail::svg_escape(title) + "</text>\n";
  o += "<text x=\"" + num(left, 0) + "\" y=\"" + num(H - 12, 0) + "\" font-family=\"sans-serif\" font-size=\"12\">longest arrow " +
       num(lmax, 3) + " m (arrows x" + num(arrow / s, 1) + " relative to the map); map extent " + num(span, 1) + " m</text>\n";
  for (std::size_t i = 0; i < origins_m.size(); ++i) {
    const double l = vectors_m[i].head<2>().norm();
    const double f = lmax > 0.0 ? l / lmax : 0.0;
    const int r = static_cast<int>(255 * f), b = static_cast<int>(255 * (1 - f));
    const double ax = X(origins_m[i].x()), ay = Y(origins_m[i].y());
    const double bx = ax + vectors_m[i].x() * arrow, by = ay - vectors_m[i].y() * arrow;
    const std::string col = "rgb(" + std::to_string(r) + ",0," + std::to_string(b) + ")";
    o += "<line x1=\"" + num(ax) + "\" y1=\"" + num(ay) + "\" x2=\"" + num(bx) + "\" y2=\"" + num(by) + "\" stroke=\"" + col +
         "\" stroke-width=\"1.5\"/><circle cx=\"" + num(bx) + "\" cy=\"" + num(by) + "\" r=\"2\" fill=\"" + col + "\"/>\n";
  }
  o += "</svg>\n";
  return o;
}

}  // namespace sylva::ba
