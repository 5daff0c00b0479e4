// The gnuplot figures of the reports (reports/figure.hpp): what is drawn, gaps, errors.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "figure.hpp"
#include "reports/synthetic.hpp"
#include "support/page.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff::reports;
using namespace vff::test;

TEST_CASE("figure: gnuplot draws series, second axis, markers and bands, deterministically", "[figure]") {
  const fs::path dir = fresh_dir("report_figure_basic");
  Figure f;
  f.title = "Contact force";
  f.x.label = "t [s]";
  f.y.label = "λ [generalised]";
  f.y2.label = "f_n [N]";
  Series a, b;
  a.name = "λ";
  b.name = "f_n";
  b.second_axis = true;
  b.style = Style::dashed;
  for (int i = 0; i < kRows; ++i) {
    const double t = kTEnd * i / (kRows - 1);
    a.x.push_back(t);
    a.y.push_back(std::sin(t));
    b.x.push_back(t);
    b.y.push_back(std::cos(t) / kGradPhi);
  }
  f.series = {a, b};
  f.markers = {{kImpact, "impact"}, {2 * kImpact, "impact"}, {10 * kTEnd, "impact"}};  // last: outside, dropped
  f.shaded = {{kImpact, kTEnd, "contact phase"}};

  const std::string svg = render_svg(f, dir.string());
  CHECK(svg.find("<svg") != std::string::npos);
  CHECK(longest_data_path(svg) > kMinCurveChars);
  CHECK(svg.find("contact phase") != std::string::npos);  // band legend entry
  CHECK(count(svg, ">impact</tspan>") == 1);              // one legend entry for both markers
  CHECK(svg.find("<title>Contact force</title>") != std::string::npos);
  CHECK(svg.find("gnuplot_plot_2") != std::string::npos);  // the second-axis series was plotted
  CHECK(render_svg(f, dir.string()) == svg);               // deterministic
  CHECK(fs::is_empty(dir));                                // temporary directory removed
}

TEST_CASE("figure: NaN, inf and non-positive values on a log axis never break gnuplot", "[figure]") {
  const fs::path dir = fresh_dir("report_figure_nan");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Figure f;
  f.title = "gaps";
  f.x.label = "t [s]";
  f.y.label = "|r| [1/s]";
  f.y.log = true;
  Series good, zeros;
  good.name = "r_{feas}";
  zeros.name = "r_{model}";
  for (int i = 0; i < kRows; ++i) {
    good.x.push_back(i);
    good.y.push_back(i % 7 == 0 ? nan : i % 11 == 0 ? inf : i % 13 == 0 ? -inf : i % 17 == 0 ? 0.0 : 1.0 + i);
    zeros.x.push_back(i);
    zeros.y.push_back(0.0);
  }
  zeros.x.push_back(nan);  // columns of unequal length: the shorter decides
  f.series = {good, zeros};
  const std::string svg = render_svg(f, dir.string());
  CHECK(longest_data_path(svg) > kMinCurveChars);
  CHECK(svg.find("not drawn") != std::string::npos);  // the all-zero series is named, not drawn

  Figure empty;
  empty.title = "nothing";
  empty.y.log = true;
  Series all_nan;
  all_nan.name = "none";
  all_nan.x = {0.0, 1.0};
  all_nan.y = {nan, nan};
  empty.series = {all_nan};
  const std::string svg_empty = render_svg(empty, dir.string());
  CHECK(svg_empty.find("no finite data to plot") != std::string::npos);
  Figure no_series;
  CHECK(render_svg(no_series, dir.string()).find("no finite data to plot") != std::string::npos);
  CHECK(fs::is_empty(dir));
}

TEST_CASE("figure: a missing or failing gnuplot is one clear runtime_error", "[figure]") {
  const fs::path dir = fresh_dir("report_figure_errors");
  Figure f;
  f.title = "x";
  f.series = {make_series("a", {0.0, 1.0}, {0.0, 1.0})};
  try {
    render_svg(f, dir.string(), "/nonexistent/vff-no-gnuplot");
    FAIL("no exception for a missing gnuplot");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CHECK(m.find("not found") != std::string::npos);
    CHECK(m.find('\n') == std::string::npos);
  }
  try {
    render_svg(f, dir.string(), "false");  // a program that exits with status 1
    FAIL("no exception for a failing gnuplot");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CHECK(m.find("exited with status 1") != std::string::npos);
    CHECK(m.find('\n') == std::string::npos);
  }
  CHECK(fs::is_empty(dir));  // removed on error too
  CHECK(gnuplot_literal("r_feas^2 {x}") == "r\\_feas\\^2 \\{x\\}");
}

constexpr double kAxisEndTolerance = 1e-12;  ///< relative: gnuplot's round-off through log10 and back

TEST_CASE("figure: the svg carries its plot area and axis ends for the read-out", "[figure]") {
  const fs::path dir = fresh_dir("report_figure_axes");
  Figure f;
  f.title = "axes";
  f.x = {"t [s]", false, 0.0, 10.0, false};
  f.y = {"r_{feas} " + gnuplot_literal("\"a\" & <b>") + " [1/s]", true, 1e-3, 1e2, false};
  f.y2 = {gnuplot_literal("f_n") + " [N]", false, std::nullopt, std::nullopt, true};  // autoscaled to [-1, 1]
  Series s = make_series("", {1.0, 2.0}, {1.0, -1.0});
  s.second_axis = true;
  f.series = {make_series("", {1.0, 2.0}, {0.1, 1.0}), s};
  const std::string svg = render_svg(f, dir.string());
  const auto root = svg.substr(svg.find("<svg"), svg.find('>', svg.find("<svg")) - svg.find("<svg"));
  INFO(root);
  CHECK(root.find(" data-vff-x=\"0 10 lin\" data-vff-xlabel=\"t [s]\"") != std::string::npos);
  const auto y_at = root.find(" data-vff-y=\"");
  REQUIRE(y_at != std::string::npos);
  std::istringstream y(root.substr(y_at + 13));
  double y_lo = 0, y_hi = 0;
  std::string y_scale;
  REQUIRE(y >> y_lo >> y_hi >> y_scale);
  CHECK(y_lo == Approx(1e-3).epsilon(kAxisEndTolerance));  // gnuplot's 10^-3 is 0.000999999999999999
  CHECK(y_hi == Approx(1e2).epsilon(kAxisEndTolerance));
  CHECK(y_scale == "log\"");
  CHECK(root.find(" data-vff-ylabel=\"r_feas &quot;a&quot; &amp; &lt;b&gt; [1/s]\"") != std::string::npos);
  CHECK(root.find(" data-vff-y2=\"1 -1 lin\" data-vff-y2label=\"f_n [N]\"") != std::string::npos);  // reversed: 1 at the bottom
  // The plot area lies inside the viewBox, left of the right margin gnuplot keeps for y2 tics.
  const auto at = root.find(" data-vff-plot=\"");
  REQUIRE(at != std::string::npos);
  std::istringstream box(root.substr(at + 16));
  double left = 0, top = 0, right = 0, bottom = 0;
  REQUIRE(box >> left >> top >> right >> bottom);
  CHECK(0 < left);
  CHECK(left < right);
  CHECK(right < f.width);
  CHECK(0 < top);
  CHECK(top < bottom);
  CHECK(bottom < f.height);

  Figure one_axis = f;
  one_axis.series.pop_back();  // no series on y2: no y2 read-out
  CHECK(render_svg(one_axis, dir.string()).find("data-vff-y2") == std::string::npos);
}
