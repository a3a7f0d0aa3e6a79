#pragma once
/// @file svg_plots.hpp
/// @brief Generic SVG plots beside svg.hpp's histogram: grouped box plots (Tukey
///        whiskers), line plots and scatter plots, with legends and optional log y.
///
/// Plain SVG 1.1 text, fixed number formatting (same input, same bytes). Write with
/// report::write_svg (temporary file + rename).

#include "sylva/core/error.hpp"
#include "sylva/report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace sylva::report {

/// One series of a box plot: samples[g] are the values of group g.
struct BoxSeries {
  std::string name;
  std::vector<std::vector<double>> samples;
};

/// Grouped box plot: groups along x (e.g. noise levels), one box per series in each.
struct BoxPlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<std::string> groups;  ///< group labels along x
  std::vector<BoxSeries> series;
  bool log_y = false;               ///< logarithmic y (values ≤ 0 are clamped to the smallest positive)
  /// With log_y: the axis starts no lower than this (values below are drawn at the
  /// bottom, e.g. exact results of 1e-15 m); 0 = the smallest positive value.
  double y_floor = 0.0;
  int width_px = 900;
  int height_px = 460;
};

/// A polyline series of a line or scatter plot.
struct XySeries {
  std::string name;
  std::vector<double> x, y;
};

/// Line plot (lines with point markers) or scatter plot (markers only).
struct XyPlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<XySeries> series;
  bool log_y = false;
  double y_floor = 0.0;  ///< as BoxPlot::y_floor
  bool lines = true;  ///< false: scatter
  int width_px = 720;
  int height_px = 440;
};

/// Five-number summary with Tukey whiskers (the most extreme samples within 1.5 IQR).
struct BoxStats {
  double q1 = 0, median = 0, q3 = 0, whisker_lo = 0, whisker_hi = 0;
  std::vector<double> outliers;
  std::size_t n = 0;
};

/// @brief Quartiles by linear interpolation (type 7), whiskers, outliers; non-finite
///        samples are ignored. Empty input gives n = 0.
inline BoxStats box_stats(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  BoxStats b;
  b.n = v.size();
  if (v.empty()) return b;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) {
    const double h = p * double(v.size() - 1);
    const std::size_t i = static_cast<std::size_t>(std::floor(h));
    const double f = h - double(i);
    return i + 1 < v.size() ? v[i] + f * (v[i + 1] - v[i]) : v[i];
  };
  b.q1 = q(0.25);
  b.median = q(0.5);
  b.q3 = q(0.75);
  const double iqr = b.q3 - b.q1, lo = b.q1 - 1.5 * iqr, hi = b.q3 + 1.5 * iqr;
  b.whisker_lo = b.q3;
  b.whisker_hi = b.q1;
  for (double x : v) {
    if (x < lo || x > hi) {
      b.outliers.push_back(x);
      continue;
    }
    b.whisker_lo = std::min(b.whisker_lo, x);
    b.whisker_hi = std::max(b.whisker_hi, x);
  }
  return b;
}

namespace detail {

inline const char* palette(std::size_t i) {
  static const char* c[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
  return c[i % 8];
}

/// y axis mapping (linear or log10) and tick values.
struct YAxis {
  double lo = 0, hi = 1;
  bool log = false;
  double top = 0, height = 1;
  double map(double v) const {
    const double a = log ? std::log10(std::max(v, lo)) : std::min(std::max(v, lo), hi);
    const double l = log ? std::log10(lo) : lo, h = log ? std::log10(hi) : hi;
    return top + height - (a - l) / (h - l) * height;
  }
  std::vector<double> ticks() const {
    std::vector<double> t;
    if (log) {
      for (double e = std::floor(std::log10(lo)); e <= std::ceil(std::log10(hi)); e += 1.0) {
        const double v = std::pow(10.0, e);
        if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) t.push_back(v);
      }
      if (t.size() < 2) t = {lo, hi};
    } else {
      for (int k = 0; k <= 5; ++k) t.push_back(lo + (hi - lo) * k / 5.0);
    }
    return t;
  }
};

inline YAxis make_y_axis(double lo, double hi, bool log, double top, double height) {
  YAxis a;
  a.log = log;
  a.top = top;
  a.height = height;
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (log) {
    if (!(lo > 0)) lo = hi > 0 ? hi * 1e-3 : 1e-3;
    if (!(hi > lo)) hi = lo * 10;
    a.lo = std::pow(10.0, std::floor(std::log10(lo)));
    a.hi = std::pow(10.0, std::ceil(std::log10(hi)));
  } else {
    if (lo > 0 && lo < 0.5 * hi) lo = 0;  // start at zero when the data are well above it
    if (!(hi > lo)) hi = lo + 1;
    const double pad = 0.05 * (hi - lo);
    a.lo = lo == 0 ? 0 : lo - pad;
    a.hi = hi + pad;
  }
  return a;
}

/// Tick text with 3 significant digits (also for tiny log-axis values).
inline std::string axis_label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

inline std::string svg_header(double W, double H, const std::string& title) {
  using detail::num;
  std::string s = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(W, 0) + "\" height=\"" + num(H, 0) + "\" viewBox=\"0 0 " +
       num(W, 0) + " " + num(H, 0) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + num(W, 0) + "\" height=\"" + num(H, 0) + "\" fill=\"white\"/>\n";
  s += "<text x=\"" + num(W / 2) + "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" + svg_escape(title) + "</text>\n";
  return s;
}

inline std::string y_axis_svg(const YAxis& y, double left, double right_x, const std::string& label, double H) {
  using detail::num;
  std::string s = "<g font-size=\"11\">\n";
  for (double v : y.ticks()) {
    const double yp = y.map(v);
    s += "<line x1=\"" + num(left) + "\" y1=\"" + num(yp) + "\" x2=\"" + num(right_x) + "\" y2=\"" + num(yp) +
         "\" stroke=\"#e0e0e0\"/>\n";
    s += "<text x=\"" + num(left - 6) + "\" y=\"" + num(yp + 4) + "\" text-anchor=\"end\">" + axis_label(v) + "</text>\n";
  }
  s += "</g>\n";
  s += "<line x1=\"" + num(left) + "\" y1=\"" + num(y.top) + "\" x2=\"" + num(left) + "\" y2=\"" + num(y.top + y.height) +
       "\" stroke=\"black\"/>\n";
  s += "<line x1=\"" + num(left) + "\" y1=\"" + num(y.top + y.height) + "\" x2=\"" + num(right_x) + "\" y2=\"" +
       num(y.top + y.height) + "\" stroke=\"black\"/>\n";
  const double cy = y.top + y.height / 2;
  s += "<text x=\"16\" y=\"" + num(cy) + "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " + num(cy) + ")\">" +
       svg_escape(label) + "</text>\n";
  (void)H;
  return s;
}

inline std::string legend_svg(const std::vector<std::string>& names, double x, double y) {
  using detail::num;
  std::string s = "<g font-size=\"11\">\n";
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double yy = y + 16.0 * double(i);
    s += "<rect x=\"" + num(x) + "\" y=\"" + num(yy - 9) + "\" width=\"12\" height=\"10\" fill=\"" + palette(i) + "\"/>\n";
    s += "<text x=\"" + num(x + 17) + "\" y=\"" + num(yy) + "\">" + svg_escape(names[i]) + "</text>\n";
  }
  s += "</g>\n";
  return s;
}

}  // namespace detail

/// @brief SVG text of a grouped box plot (box = quartiles, line = median, whiskers
///        = Tukey 1.5 IQR, circles = outliers), legend on the right.
/// @throws sylva::Error when a series does not have one sample list per group, or
///         there are no groups or series.
inline std::string svg_box_plot(const BoxPlot& p) {
  if (p.groups.empty() || p.series.empty()) fail("svg_box_plot: need at least one group and one series");
  for (const auto& s : p.series)
    if (s.samples.size() != p.groups.size())
      fail("svg_box_plot: series '", s.name, "' has ", s.samples.size(), " sample lists for ", p.groups.size(), " groups");
  const double W = p.width_px, H = p.height_px;
  const double left = 70, legend_w = 130, top = 40, bottom = 55;
  const double pw = W - left - legend_w - 20, ph = H - top - bottom;
  std::vector<std::vector<BoxStats>> st(p.series.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, minpos = lo;
  for (std::size_t s = 0; s < p.series.size(); ++s)
    for (const auto& v : p.series[s].samples) {
      st[s].push_back(box_stats(v));
      for (double x : v)
        if (std::isfinite(x)) {
          lo = std::min(lo, x);
          hi = std::max(hi, x);
          if (x > 0) minpos = std::min(minpos, x);
        }
    }
  if (p.log_y && p.y_floor > 0) minpos = std::max(minpos, p.y_floor), hi = std::max(hi, p.y_floor);
  const detail::YAxis y = detail::make_y_axis(p.log_y ? minpos : lo, hi, p.log_y, top, ph);
  using detail::num;
  std::string s = detail::svg_header(W, H, p.title);
  s += detail::y_axis_svg(y, left, left + pw, p.y_label, H);
  const double gw = pw / double(p.groups.size());
  const double bw = std::min(28.0, 0.8 * gw / double(p.series.size()));
  for (std::size_t g = 0; g < p.groups.size(); ++g) {
    const double gx = left + gw * (double(g) + 0.5);
    s += "<text x=\"" + num(gx) + "\" y=\"" + num(top + ph + 18) + "\" text-anchor=\"middle\">" +
         detail::svg_escape(p.groups[g]) + "</text>\n";
    for (std::size_t k = 0; k < p.series.size(); ++k) {
      const BoxStats& b = st[k][g];
      if (b.n == 0) continue;
      const double cx = gx + (double(k) - 0.5 * double(p.series.size() - 1)) * bw * 1.1;
      const char* col = detail::palette(k);
      const double yq1 = y.map(b.q1), yq3 = y.map(b.q3), ym = y.map(b.median);
      s += "<g stroke=\"" + std::string(col) + "\" fill=\"none\">\n";
      s += "<line x1=\"" + num(cx) + "\" y1=\"" + num(y.map(b.whisker_lo)) + "\" x2=\"" + num(cx) + "\" y2=\"" + num(yq1) + "\"/>\n";
      s += "<line x1=\"" + num(cx) + "\" y1=\"" + num(yq3) + "\" x2=\"" + num(cx) + "\" y2=\"" + num(y.map(b.whisker_hi)) + "\"/>\n";
      s += "<rect x=\"" + num(cx - bw / 2) + "\" y=\"" + num(yq3) + "\" width=\"" + num(bw) + "\" height=\"" +
           num(std::max(0.5, yq1 - yq3)) + "\" fill=\"" + col + "\" fill-opacity=\"0.35\"/>\n";
      s += "<line x1=\"" + num(cx - bw / 2) + "\" y1=\"" + num(ym) + "\" x2=\"" + num(cx + bw / 2) + "\" y2=\"" + num(ym) +
           "\" stroke-width=\"2\"/>\n";
      for (double o : b.outliers)
        s += "<circle cx=\"" + num(cx) + "\" cy=\"" + num(y.map(o)) + "\" r=\"2\"/>\n";
      s += "</g>\n";
    }
  }
  s += "<text x=\"" + num(left + pw / 2) + "\" y=\"" + num(H - 12) + "\" text-anchor=\"middle\">" +
       detail::svg_escape(p.x_label) + "</text>\n";
  std::vector<std::string> names;
  for (const auto& se : p.series) names.push_back(se.name);
  s += detail::legend_svg(names, left + pw + 20, top + 10);
  s += "</svg>\n";
  return s;
}

/// @brief SVG text of a line plot (or scatter plot with lines = false), legend on
///        the right. Non-finite points are skipped.
/// @throws sylva::Error when a series has x and y of different lengths or there is none.
inline std::string svg_xy_plot(const XyPlot& p) {
  if (p.series.empty()) fail("svg_xy_plot: need at least one series");
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo, minpos = xlo;
  for (const auto& s : p.series) {
    if (s.x.size() != s.y.size()) fail("svg_xy_plot: series '", s.name, "' has ", s.x.size(), " x and ", s.y.size(), " y");
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xlo = std::min(xlo, s.x[i]);
      xhi = std::max(xhi, s.x[i]);
      ylo = std::min(ylo, s.y[i]);
      yhi = std::max(yhi, s.y[i]);
      if (s.y[i] > 0) minpos = std::min(minpos, s.y[i]);
    }
  }
  if (!std::isfinite(xlo)) xlo = 0, xhi = 1;
  if (!(xhi > xlo)) xhi = xlo + 1;
  const double W = p.width_px, H = p.height_px;
  const double left = 70, legend_w = 130, top = 40, bottom = 55;
  const double pw = W - left - legend_w - 20, ph = H - top - bottom;
  if (p.log_y && p.y_floor > 0) minpos = std::max(minpos, p.y_floor), yhi = std::max(yhi, p.y_floor);
  const detail::YAxis y = detail::make_y_axis(p.log_y ? minpos : ylo, yhi, p.log_y, top, ph);
  auto X = [&](double x) { return left + (x - xlo) / (xhi - xlo) * pw; };
  using detail::num;
  std::string s = detail::svg_header(W, H, p.title);
  s += detail::y_axis_svg(y, left, left + pw, p.y_label, H);
  for (int k = 0; k <= 4; ++k) {
    const double xv = xlo + (xhi - xlo) * k / 4.0;
    s += "<text x=\"" + num(X(xv)) + "\" y=\"" + num(top + ph + 18) + "\" text-anchor=\"middle\" font-size=\"11\">" +
         detail::tick(xv) + "</text>\n";
  }
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const auto& se = p.series[k];
    const char* col = detail::palette(k);
    std::string pts;
    for (std::size_t i = 0; i < se.x.size(); ++i) {
      if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) continue;
      pts += num(X(se.x[i])) + "," + num(y.map(se.y[i])) + " ";
      s += "<circle cx=\"" + num(X(se.x[i])) + "\" cy=\"" + num(y.map(se.y[i])) + "\" r=\"3\" fill=\"" + col + "\"/>\n";
    }
    if (p.lines && !pts.empty())
      s += "<polyline points=\"" + pts + "\" fill=\"none\" stroke=\"" + col + "\" stroke-width=\"1.5\"/>\n";
  }
  s += "<text x=\"" + num(left + pw / 2) + "\" y=\"" + num(H - 12) + "\" text-anchor=\"middle\">" +
       detail::svg_escape(p.x_label) + "</text>\n";
  std::vector<std::string> names;
  for (const auto& se : p.series) names.push_back(se.name);
  s += detail::legend_svg(names, left + pw + 20, top + 10);
  s += "</svg>\n";
  return s;
}

}  // namespace sylva::report
