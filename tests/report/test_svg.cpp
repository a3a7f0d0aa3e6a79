#include "sylva/report/svg.hpp"

#include <doctest/doctest.h>

#include <regex>
#include <string>
#include <vector>

using namespace sylva::report;

TEST_CASE("svg_histogram: one bar per bin, heights proportional to counts, markers, escaping") {
  HistogramPlot h;
  h.title = "distances <p2p>";
  h.x_label = "distance (m)";
  h.edges = {0.0, 0.1, 0.2, 0.3, 0.4};
  h.counts = {10, 40, 20, 0};
  h.markers = {{"mean", 0.15}, {"outside", 9.0}};
  const std::string s = svg_histogram(h);
  CHECK(s.find("<svg") != std::string::npos);
  CHECK(s.find("distances &lt;p2p&gt;") != std::string::npos);
  // the bars: <rect x=".." y=".." width=".." height="H"/> inside the bar group
  const std::string bars = s.substr(s.find("<g fill=\"#4a7ab5\""), s.find("</g>") - s.find("<g fill=\"#4a7ab5\""));
  std::regex re("height=\"([0-9.]+)\"");
  std::vector<double> heights;
  for (auto it = std::sregex_iterator(bars.begin(), bars.end(), re); it != std::sregex_iterator(); ++it)
    heights.push_back(std::stod((*it)[1]));
  REQUIRE(heights.size() == 4);
  const double plot_h = 420 - 40 - 55;  // height - top - bottom margins
  CHECK(heights[1] == doctest::Approx(plot_h).epsilon(1e-3));
  CHECK(heights[0] == doctest::Approx(plot_h / 4).epsilon(1e-2));
  CHECK(heights[2] == doctest::Approx(plot_h / 2).epsilon(1e-2));
  CHECK(heights[3] == 0.0);
  CHECK(s.find(">mean<") != std::string::npos);
  CHECK(s.find(">outside<") == std::string::npos);  // off the axis: not drawn
  CHECK(svg_histogram(h) == s);                      // deterministic
}

TEST_CASE("svg_histogram: bad input names the problem") {
  HistogramPlot h;
  h.edges = {0, 1};
  h.counts = {1, 2};
  CHECK_THROWS_WITH(svg_histogram(h), doctest::Contains("need counts.size() + 1 edges, got 2 edges for 2 bins"));
  h.edges = {0, 1, 1};
  CHECK_THROWS_WITH(svg_histogram(h), doctest::Contains("finite and increasing (edge 1)"));
}
