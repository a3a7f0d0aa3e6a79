#pragma once
/// @file svg.hpp
/// @brief Small self-contained SVG plots for reports (no dependency): a histogram
///        with optional vertical marker lines (mean, percentiles).
///
/// The output is plain SVG 1.1 text; write it with `write_svg` (temporary file +
/// rename). Numbers are printed with a fixed precision, so the same input gives the
/// same bytes.

#include "sylva/core/error.hpp"
#include "sylva/io/detail/atomic_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace sylva::report {

/// A histogram to draw: bins.size() + 1 ascending edges and one count per bin.
struct HistogramPlot {
  std::string title;
  std::string x_label = "value";
  std::string y_label = "count";
  std::vector<double> edges;
  std::vector<std::size_t> counts;
  /// Vertical lines at x with a label (e.g. {"mean", 0.12}, {"p95", 0.31}).
  std::vector<std::pair<std::string, double>> markers;
  int width_px = 720;
  int height_px = 420;
};

namespace detail {
inline std::string svg_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}
inline std::string num(double v, int precision = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", precision, v);
  return buf;
}
/// Tick label with about 3 significant digits.
inline std::string tick(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", std::fabs(v) < 1e-12 ? 0.0 : v);
  return buf;
}
}  // namespace detail

/// @brief SVG text of a histogram (bars, axes with 5 ticks each, title, labels,
///        markers).
/// @throws sylva::Error when edges.size() != counts.size() + 1, there is no bin, or
///         the edges are not finite and increasing.
inline std::string svg_histogram(const HistogramPlot& h) {
  if (h.counts.empty() || h.edges.size() != h.counts.size() + 1)
    fail("svg_histogram: need counts.size() + 1 edges, got ", h.edges.size(), " edges for ", h.counts.size(), " bins");
  for (std::size_t i = 0; i + 1 < h.edges.size(); ++i)
    if (!std::isfinite(h.edges[i]) || !std::isfinite(h.edges[i + 1]) || !(h.edges[i] < h.edges[i + 1]))
      fail("svg_histogram: edges must be finite and increasing (edge ", i, ")");
  const double W = h.width_px, H = h.height_px;
  const double left = 70, right = 20, top = 40, bottom = 55;
  const double pw = W - left - right, ph = H - top - bottom;
  const double x0 = h.edges.front(), x1 = h.edges.back();
  const std::size_t cmax = std::max<std::size_t>(1, *std::max_element(h.counts.begin(), h.counts.end()));
  auto X = [&](double x) { return left + (x - x0) / (x1 - x0) * pw; };
  auto Y = [&](double c) { return top + ph - c / static_cast<double>(cmax) * ph; };
  using detail::num;
  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(W, 0) + "\" height=\"" + num(H, 0) +
       "\" viewBox=\"0 0 " + num(W, 0) + " " + num(H, 0) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + num(W, 0) + "\" height=\"" + num(H, 0) + "\" fill=\"white\"/>\n";
  s += "<text x=\"" + num(W / 2) + "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" + detail::svg_escape(h.title) + "</text>\n";
  s += "<g fill=\"#4a7ab5\" stroke=\"#2d4f7c\" stroke-width=\"0.5\">\n";
  for (std::size_t b = 0; b < h.counts.size(); ++b) {
    const double xa = X(h.edges[b]), xb = X(h.edges[b + 1]), y = Y(static_cast<double>(h.counts[b]));
    s += "<rect x=\"" + num(xa) + "\" y=\"" + num(y) + "\" width=\"" + num(std::max(0.0, xb - xa)) + "\" height=\"" +
         num(top + ph - y) + "\"/>\n";
  }
  s += "</g>\n";
  // axes
  s += "<g stroke=\"black\" stroke-width=\"1\">\n";
  s += "<line x1=\"" + num(left) + "\" y1=\"" + num(top + ph) + "\" x2=\"" + num(left + pw) + "\" y2=\"" + num(top + ph) + "\"/>\n";
  s += "<line x1=\"" + num(left) + "\" y1=\"" + num(top) + "\" x2=\"" + num(left) + "\" y2=\"" + num(top + ph) + "\"/>\n";
  s += "</g>\n<g>\n";
  for (int k = 0; k <= 4; ++k) {
    const double xv = x0 + (x1 - x0) * k / 4.0, xp = X(xv);
    s += "<line x1=\"" + num(xp) + "\" y1=\"" + num(top + ph) + "\" x2=\"" + num(xp) + "\" y2=\"" + num(top + ph + 5) +
         "\" stroke=\"black\"/>\n";
    s += "<text x=\"" + num(xp) + "\" y=\"" + num(top + ph + 18) + "\" text-anchor=\"middle\">" + detail::tick(xv) + "</text>\n";
    const double cv = static_cast<double>(cmax) * k / 4.0, yp = Y(cv);
    s += "<line x1=\"" + num(left - 5) + "\" y1=\"" + num(yp) + "\" x2=\"" + num(left) + "\" y2=\"" + num(yp) +
         "\" stroke=\"black\"/>\n";
    s += "<text x=\"" + num(left - 8) + "\" y=\"" + num(yp + 4) + "\" text-anchor=\"end\">" + detail::tick(cv) + "</text>\n";
  }
  s += "</g>\n";
  s += "<text x=\"" + num(left + pw / 2) + "\" y=\"" + num(H - 12) + "\" text-anchor=\"middle\">" + detail::svg_escape(h.x_label) + "</text>\n";
  s += "<text x=\"16\" y=\"" + num(top + ph / 2) + "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " + num(top + ph / 2) + ")\">" +
       detail::svg_escape(h.y_label) + "</text>\n";
  for (const auto& [label, x] : h.markers) {
    if (!std::isfinite(x) || x < x0 || x > x1) continue;
    const double xp = X(x);
    s += "<line x1=\"" + num(xp) + "\" y1=\"" + num(top) + "\" x2=\"" + num(xp) + "\" y2=\"" + num(top + ph) +
         "\" stroke=\"#c0392b\" stroke-width=\"1.5\" stroke-dasharray=\"5,3\"/>\n";
    s += "<text x=\"" + num(xp + 3) + "\" y=\"" + num(top + 12) + "\" fill=\"#c0392b\">" + detail::svg_escape(label) + "</text>\n";
  }
  s += "</svg>\n";
  return s;
}

/// @brief Writes SVG text to `path` atomically.
/// @throws sylva::Error when the file cannot be written.
inline void write_svg(const std::string& path, const std::string& svg) { io::detail::write_text_file(path, svg); }

}  // namespace sylva::report
