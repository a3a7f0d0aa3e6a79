#pragma once
/// @file confusion_svg.hpp
/// @brief sylva::classify::confusion_svg — a confusion matrix as an SVG chart: one
///        cell per (reference, predicted) pair, shaded by the share of the reference
///        class (row-normalised), labelled with count and percentage; per-class
///        producer's / user's accuracy in the margins, OA and kappa in the title.

#include "sylva/classify/metrics.hpp"
#include "sylva/io/detail/atomic_file.hpp"

#include <cstdio>
#include <sstream>
#include <string>

namespace sylva::classify {

namespace detail {
inline std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}
}  // namespace detail

/// @brief SVG text of the chart (self-contained, no external fonts or scripts).
/// @param title optional first line of the title
inline std::string confusion_svg(const ConfusionMatrix& m, const std::string& title = "Confusion matrix") {
  const int k = static_cast<int>(m.size());
  const int cell = 90, left = 150, top = 90, right = 110, bottom = 90;
  const int width = left + k * cell + right, height = top + k * cell + bottom;
  std::ostringstream os;
  char buf[256];
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
     << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\">\n";
  os << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  std::snprintf(buf, sizeof buf, "OA %.1f %%, kappa %.3f, %zu samples", 100.0 * m.overall_accuracy(), m.kappa(), m.total());
  os << "<text x=\"" << width / 2 << "\" y=\"28\" text-anchor=\"middle\" font-size=\"18\">" << detail::xml_escape(title)
     << "</text>\n<text x=\"" << width / 2 << "\" y=\"52\" text-anchor=\"middle\" font-size=\"14\">" << buf << "</text>\n";
  os << "<text x=\"" << left + k * cell / 2 << "\" y=\"" << top - 10
     << "\" text-anchor=\"middle\" font-size=\"13\" fill=\"#444\">predicted</text>\n";
  os << "<text transform=\"translate(18," << top + k * cell / 2
     << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"13\" fill=\"#444\">reference</text>\n";
  for (int i = 0; i < k; ++i) {
    const std::size_t row = m.row_sum(static_cast<std::size_t>(i));
    for (int j = 0; j < k; ++j) {
      const std::size_t n = m.count(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
      const double share = row ? static_cast<double>(n) / static_cast<double>(row) : 0.0;
      // white -> dark green (diagonal) or dark red (off-diagonal)
      const int g = static_cast<int>(255 - 175 * share), rb = static_cast<int>(255 - 215 * share);
      if (i == j) std::snprintf(buf, sizeof buf, "rgb(%d,%d,%d)", rb, g, rb);
      else std::snprintf(buf, sizeof buf, "rgb(%d,%d,%d)", g + 0, rb, rb);
      const int x = left + j * cell, y = top + i * cell;
      os << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << cell << "\" height=\"" << cell << "\" fill=\"" << buf
         << "\" stroke=\"#888\"/>\n";
      const char* ink = share > 0.55 ? "white" : "black";
      os << "<text x=\"" << x + cell / 2 << "\" y=\"" << y + cell / 2 - 4 << "\" text-anchor=\"middle\" font-size=\"16\" fill=\""
         << ink << "\">" << n << "</text>\n";
      std::snprintf(buf, sizeof buf, "%.1f %%", 100.0 * share);
      os << "<text x=\"" << x + cell / 2 << "\" y=\"" << y + cell / 2 + 16 << "\" text-anchor=\"middle\" font-size=\"12\" fill=\""
         << ink << "\">" << buf << "</text>\n";
    }
    os << "<text x=\"" << left - 8 << "\" y=\"" << top + i * cell + cell / 2 + 5 << "\" text-anchor=\"end\" font-size=\"14\">"
       << detail::xml_escape(m.names()[static_cast<std::size_t>(i)]) << "</text>\n";
    std::snprintf(buf, sizeof buf, "PA %.1f %%", 100.0 * m.producers_accuracy(static_cast<std::size_t>(i)));
    os << "<text x=\"" << left + k * cell + 8 << "\" y=\"" << top + i * cell + cell / 2 + 5 << "\" font-size=\"12\">" << buf
       << "</text>\n";
  }
  for (int j = 0; j < k; ++j) {
    os << "<text x=\"" << left + j * cell + cell / 2 << "\" y=\"" << top + k * cell + 20
       << "\" text-anchor=\"middle\" font-size=\"14\">" << detail::xml_escape(m.names()[static_cast<std::size_t>(j)]) << "</text>\n";
    std::snprintf(buf, sizeof buf, "UA %.1f %%", 100.0 * m.users_accuracy(static_cast<std::size_t>(j)));
    os << "<text x=\"" << left + j * cell + cell / 2 << "\" y=\"" << top + k * cell + 40
       << "\" text-anchor=\"middle\" font-size=\"12\">" << buf << "</text>\n";
  }
  os << "</svg>\n";
  return os.str();
}

/// Writes confusion_svg(m, title) to `path` (temporary file + rename).
inline void write_confusion_svg(const std::string& path, const ConfusionMatrix& m, const std::string& title = "Confusion matrix") {
  io::detail::write_text_file(path, confusion_svg(m, title));
}

}  // namespace sylva::classify
