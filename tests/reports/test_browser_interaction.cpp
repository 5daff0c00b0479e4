// The figures' read-out and zoom (html::figure_script) in headless Chromium: simulated mouse
// events over points drawn at known data coordinates must read those coordinates back, in
// every figure of a page (linear, log y with a second axis, equal axes with a reversed v
// axis, log x), before and after zooming; a page whose figures share one figure's axes (what
// a script keeping axes in globals does) must be caught.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "certificate_figures.hpp"
#include "certificate_report.hpp"
#include "figure.hpp"
#include "html.hpp"
#include "reports/synthetic.hpp"
#include "support/browser.hpp"
#include "support/figure_harness.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff::reports;
using namespace vff::test;

namespace {

/// A read value is right if within this fraction of its axis' drawn data extent (of the
/// decades on a log axis): 1.5–4 screen pixels of these figures, while reading another
/// figure's axes, a flipped axis or a margin taken for the plot area is off by tens.
constexpr double kReadoutTolerance = 1.0 / 200;
constexpr double kMarkerSize = 3.0;  ///< Series::width of the probe points

/// One axis as the test drew it: the data extent and the label the read-out must show.
struct ProbeAxis {
  double lo = 0, hi = 1;
  bool log = false;
  std::string label;  ///< plain text: the figure's enhanced-text label without its braces
};

/// A figure with a point at (x1, y1) on y and optionally one at (x2, y2) on y2.
struct Probe {
  std::string id;
  Figure figure;
  double x1 = 0, y1 = 0;
  std::optional<std::pair<double, double>> p2;
  ProbeAxis x, y, y2;
};

Series point(double x, double y, bool second_axis = false) {
  Series s = make_series("", {x}, {y}, Style::points);
  s.width = kMarkerSize;
  s.second_axis = second_axis;
  return s;
}

/// The probe figures: the points first (gnuplot's plot groups 1 and 2), then the lines that
/// span each axis' data extent. No legend: a key sample would be another symbol in group 1.
std::vector<Probe> probes() {
  std::vector<Probe> out;
  {
    Probe p;
    p.id = "fig-linear";
    Figure& f = p.figure;
    f.title = "linear, fixed ranges";
    f.x = {"t [s]", false, 0.0, 10.0, false};
    f.y = {"p_{ec,x} [m]", false, -2.0, 5.0, false};
    f.legend = Legend::none;
    p.x1 = 2.5, p.y1 = 0.75;
    f.series = {point(p.x1, p.y1), make_series("", {0, 10}, {5, -2})};
    p.x = {0, 10, false, "t [s]"}, p.y = {-2, 5, false, "p_ec,x [m]"};
    out.push_back(p);
  }
  {
    Probe p;
    p.id = "fig-log-y2";
    Figure& f = p.figure;
    f.title = "log y, second axis, autoscaled";
    f.x.label = "t [s]";
    f.y = {"V [1]", true, std::nullopt, std::nullopt, false};
    f.y2.label = "f_n [N]";
    f.legend = Legend::none;
    p.x1 = 0.3, p.y1 = 1e-4, p.p2 = {{0.7, -2.5}};
    Series y2_line = make_series("", {0, 1}, {-3, -1});
    y2_line.second_axis = true;
    f.series = {point(p.x1, p.y1), point(0.7, -2.5, true), make_series("", {0, 1}, {1e-6, 10}), y2_line};
    p.x = {0, 1, false, "t [s]"}, p.y = {1e-6, 10, true, "V [1]"}, p.y2 = {-3, -1, false, "f_n [N]"};
    out.push_back(p);
  }
  {
    Probe p;
    p.id = "fig-image";
    Figure& f = p.figure;
    f.title = "equal axes, v reversed";
    f.x.label = "u [1]";
    f.y = {"v [1]", false, std::nullopt, std::nullopt, true};
    f.equal_axes = true;
    f.legend = Legend::none;
    p.x1 = -1, p.y1 = 4;
    f.series = {point(p.x1, p.y1), make_series("", {-3, 3}, {-2, 6})};
    p.x = {-3, 3, false, "u [1]"}, p.y = {-2, 6, false, "v [1]"};
    out.push_back(p);
  }
  {
    Probe p;
    p.id = "fig-log-x";
    Figure& f = p.figure;
    f.title = "log x";
    f.x = {gnuplot_literal("ω_raw") + " [rad/s]", true, std::nullopt, std::nullopt, false};
    f.y.label = "|G| [dB]";
    f.legend = Legend::none;
    p.x1 = 3.0, p.y1 = -10;
    f.series = {point(p.x1, p.y1), make_series("", {1e-2, 1e3}, {20, -40})};
    p.x = {1e-2, 1e3, true, "ω_raw [rad/s]"}, p.y = {-40, 20, false, "|G| [dB]"};
    out.push_back(p);
  }
  return out;
}

/// The probe page: every probe figure through render_svg, html::figure and html::page.
std::string probe_page(const fs::path& dir) {
  std::string body;
  for (const Probe& p : probes()) body += html::figure(p.id, render_svg(p.figure, dir.string()), p.figure.title);
  return html::page("read-out probe", body);
}

bool near(double got, double want, const ProbeAxis& a) {
  if (!std::isfinite(got)) return false;
  if (a.log) return got > 0 && std::abs(std::log10(got / want)) <= kReadoutTolerance * std::log10(a.hi / a.lo);
  return std::abs(got - want) <= kReadoutTolerance * (a.hi - a.lo);
}

/// What is wrong with one axis of a step's read-out ("" if nothing): the data-* value and
/// the shown text ("LABEL = NUMBER") both near `want`.
std::string axis_mismatch(const json& step, const std::string& axis, const ProbeAxis& a, double want) {
  std::ostringstream why;
  const json& v = step[axis];
  const json& t = step[axis + "_text"];
  if (!v.is_string() || !t.is_string()) return axis + ": no read-out";
  const double got = std::strtod(v.get<std::string>().c_str(), nullptr);
  const std::string text = t.get<std::string>(), prefix = a.label + " = ";
  char* end = nullptr;
  const double shown = text.rfind(prefix, 0) == 0 ? std::strtod(text.c_str() + prefix.size(), &end) : NAN;
  if (!near(got, want, a)) why << axis << " = " << got << ", expected " << want << "; ";
  if (!near(shown, want, a) || (end && *end)) why << axis << " shows '" << text << "', expected " << prefix << want;
  return why.str();
}

/// Every way the harness' record of the probe page differs from the probes' coordinates.
std::vector<std::string> readout_mismatches(const json& record, const std::vector<Probe>& ps) {
  std::vector<std::string> out;
  if (!record.is_array()) return {"no harness record: " + record.dump()};
  for (const Probe& p : ps) {
    const auto fig = std::find_if(record.begin(), record.end(), [&](const json& r) { return r["id"] == p.id; });
    if (fig == record.end()) {
      out.push_back(p.id + ": not in the page");
      continue;
    }
    const std::string home = "0 0 " + std::to_string(p.figure.width) + " " + std::to_string(p.figure.height);
    std::string zoomed;
    const auto add = [&](const json& s, const std::string& what) {
      if (!what.empty()) out.push_back(p.id + " " + s["step"].get<std::string>() + ": " + what);
    };
    for (const json& s : (*fig)["steps"]) {
      const std::string step = s["step"], vb = s["viewBox"];
      if (!s["readout"].get<bool>()) add(s, "no read-out line");
      if (step == "outside") add(s, s["x"].is_null() ? "" : "a value outside the plot area");
      if (step == "hover1" || step == "wheel" || step == "box")
        add(s, axis_mismatch(s, "x", p.x, p.x1) + axis_mismatch(s, "y", p.y, p.y1));
      if (step == "hover2") add(s, axis_mismatch(s, "x", p.x, p.p2->first) + axis_mismatch(s, "y2", p.y2, p.p2->second));
      if (step == "plain-wheel" || step == "reset" || step == "outside" || step == "hover1")
        add(s, vb == home ? "" : "viewBox " + vb + ", expected " + home);
      if (step == "wheel") add(s, vb != home ? "" : "Shift+wheel did not zoom");
      if (step == "box") add(s, vb != home && vb != zoomed ? "" : "the dragged box did not zoom");
      if (step == "wheel") zoomed = vb;
    }
    if ((*fig)["steps"].size() != (p.p2 ? 7u : 6u)) out.push_back(p.id + ": steps missing");
  }
  return out;
}

/// `page` with the data-vff-* attributes of every figure replaced by those of the last one.
std::string with_last_figures_axes(std::string page) {
  std::vector<std::size_t> at;
  for (auto i = page.find("<svg data-vff-plot="); i != std::string::npos; i = page.find("<svg data-vff-plot=", i + 1))
    at.push_back(i + 4);
  REQUIRE(at.size() > 1);
  const auto attrs_at = [&](std::size_t i) { return page.substr(i, page.find('\n', i) - i); };
  const std::string last = attrs_at(at.back());
  for (auto i = at.rbegin(); i != at.rend(); ++i) page.replace(*i, attrs_at(*i).size(), last);
  return page;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : "\n") + x;
  return s;
}

}  // namespace

TEST_CASE("browser: a simulated mouse reads the data coordinates of every figure, zoomed or not", "[browser]") {
  const fs::path dir = fresh_dir("report_browser_readout");
  if (!fs::exists(chromium())) return skip(chromium() + " not installed (apt-get install chromium)");
  write_file(dir / "page.html", probe_page(dir));
  const BrowserRun b = run_harness(dir, "readout", "page.html", HarnessMode::markers);
  if (const std::string why = not_started(b); !why.empty()) return skip(why);
  const json record = harness_result(b.dom);
  INFO("harness record: " << record.dump());
  REQUIRE(record.is_array());
  REQUIRE(record.size() == probes().size());
  const std::vector<std::string> wrong = readout_mismatches(record, probes());
  INFO(joined(wrong));
  CHECK(wrong.empty());
}

TEST_CASE("browser: the read-out check catches figures that read another figure's axes", "[browser]") {
  const fs::path dir = fresh_dir("report_browser_readout_control");
  if (!fs::exists(chromium())) return skip(chromium() + " not installed (apt-get install chromium)");
  write_file(dir / "page.html", with_last_figures_axes(probe_page(dir)));
  const BrowserRun b = run_harness(dir, "control", "page.html", HarnessMode::markers);
  if (const std::string why = not_started(b); !why.empty()) return skip(why);
  const json record = harness_result(b.dom);
  REQUIRE(record.is_array());
  const std::vector<std::string> wrong = readout_mismatches(record, probes());
  INFO(joined(wrong));
  for (const Probe& p : probes()) {  // every figure but the last reads wrong coordinates
    const bool caught = std::any_of(wrong.begin(), wrong.end(), [&](const std::string& w) {
      return w.rfind(p.id + " hover1: ", 0) == 0;
    });
    CHECK(caught == (p.id != probes().back().id));
  }
}

TEST_CASE("browser: every figure of report.html has a read-out with its axes' labels", "[browser]") {
  const fs::path dir = fresh_dir("report_browser_report_readout");
  if (!fs::exists(chromium())) return skip(chromium() + " not installed (apt-get install chromium)");
  write_certificate_report((dir / "certificate").string(), synthetic_certificate(), synthetic_series());
  const BrowserRun b = run_harness(dir, "report", "certificate/report.html", HarnessMode::centre);
  if (const std::string why = not_started(b); !why.empty()) return skip(why);
  const json record = harness_result(b.dom);
  INFO("harness record: " << record.dump());
  REQUIRE(record.is_array());
  const auto figures = certificate_figures(synthetic_certificate(), synthetic_series());
  REQUIRE(record.size() == figures.size());
  const auto plain = [](const std::string& s) {  // enhanced text as the read-out shows it
    std::string out;
    for (std::size_t k = 0; k < s.size(); ++k)
      if (s[k] == '\\' && k + 1 < s.size())
        out += s[++k];
      else if (s[k] != '{' && s[k] != '}')
        out += s[k];
    return out;
  };
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const Figure& f = figures[i].figure;
    const json& s = record[i]["steps"][0];
    INFO("figure " << figures[i].id << ": " << s.dump());
    CHECK(record[i]["id"] == figures[i].id);
    const bool y2 = std::any_of(f.series.begin(), f.series.end(), [](const Series& x) { return x.second_axis; });
    REQUIRE(s["x_text"].is_string());
    REQUIRE(s["y_text"].is_string());
    CHECK(s["x_text"].get<std::string>().rfind(plain(f.x.label) + " = ", 0) == 0);
    CHECK(s["y_text"].get<std::string>().rfind(plain(f.y.label) + " = ", 0) == 0);
    CHECK(s["y2_text"].is_string() == y2);
    // the centre of the figure lies inside its data's x extent
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Series& x : f.series)
      for (double v : x.x)
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    const double x = std::strtod(s["x"].get<std::string>().c_str(), nullptr);
    CHECK(x > lo);
    CHECK(x < hi);
  }
}
