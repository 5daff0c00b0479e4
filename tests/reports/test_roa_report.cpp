// roa.html and the terminal lines of `vff roa sweep` (reports/roa_report.hpp), rendered from
// the roa.json of a real 3×3 sweep of the paper scenario: every number the page and the brief
// show is the typed result's, and a document with a member missing still renders (a dash).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <string>

#include "common/study.hpp"
#include "roa/grid.hpp"
#include "html.hpp"
#include "roa/region_sweep.hpp"
#include "roa_json.hpp"
#include "roa_report.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff;
using namespace vff::test;

namespace {

/// One small sweep, run once per process for the file's tests: θ_ee × |p_ee| at 3 × 3 points,
/// in `dir`. CTest runs each test case in its own process, two at a time: a directory shared
/// between them was removed by one while the other wrote into it ("cannot remove: Directory
/// not empty", seen in CI), so each caller names its own.
const roa::RegionSweepResult& small_sweep(const std::string& dir) {
  static const roa::RegionSweepResult r = [&] {
    const Study st = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml");
    roa::RegionSweepOptions o;
    o.axes = {roa::parse_axis("theta_ee:0:1:3"), roa::parse_axis("p_ee_norm:0:0.3:3")};
    o.out_dir = fresh_dir(dir).string();
    o.threads = 1;
    o.resume = false;
    o.progress = roa::ProgressMode::off;
    o.convergence_tol = st.cert.convergence_tol;
    return roa::run_region_sweep(st.model, o);
  }();
  return r;
}

std::string six(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

TEST_CASE("roa report: the page and the brief show the sweep's own numbers", "[reports][roa]") {
  const roa::RegionSweepResult& r = small_sweep("roa_report_sweep_page");
  REQUIRE(r.summarised());
  const fs::path dir = fresh_dir("roa_report_page");
  const std::string brief = reports::write_region_outputs(dir.string(), r);
  const std::string page = read_file(dir / "roa.html");
  const json doc = json::parse(read_file(dir / "roa.json"));
  CHECK(doc == reports::roa_json(r.main, r.variants, r.comparison));  // the file is the typed result's document

  // c*, each label's count and the total, the soundness verdict: on the page and in the brief
  const std::string c_star = six(r.main.level.c);
  CHECK(page.find("c* = " + c_star + " &nbsp; conservativeness ratio") != std::string::npos);  // the header
  CHECK(brief.find("(c* = " + c_star + ", ") != std::string::npos);
  std::int64_t total = 0;
  for (const auto& [label, count] : r.main.labels) {
    INFO(label);
    total += count;
    // the label table's row: the label (after its colour key), then its count
    CHECK(page.find("</span> " + reports::html::escape(label) + "</td><td>" + std::to_string(count) + "</td></tr>") !=
          std::string::npos);
    CHECK(brief.find(label + " " + std::to_string(count)) != std::string::npos);
  }
  CHECK(total == 9);
  CHECK(page.find("<tr><td>total</td><td>9</td></tr>") != std::string::npos);
  CHECK(brief.find(r.main.soundness.verdict()) != std::string::npos);
  CHECK(page.find(reports::html::escape(r.main.soundness.verdict())) != std::string::npos);
  CHECK(page.find(r.main.soundness.sound() ? ">SAMPLED CHECK PASSED</span>" : ">VIOLATED</span>") != std::string::npos);
  // the slice map is drawn (inline SVG)
  CHECK(page.find("<svg") != std::string::npos);
}

TEST_CASE("roa report: a document without a member renders it as a dash, and the brief too", "[reports][roa]") {
  const roa::RegionSweepResult& r = small_sweep("roa_report_sweep_missing");
  REQUIRE(r.summarised());
  json doc = reports::roa_json(r.main, r.variants, r.comparison);
  doc.erase("c_star");
  const fs::path dir = fresh_dir("roa_report_missing");
  REQUIRE_NOTHROW(reports::write_roa_report(dir.string(), doc));
  const std::string page = read_file(dir / "roa.html");
  // the header's c* is the document's c_star (the estimator section keeps its own record)
  CHECK(page.find("c* = — &nbsp; conservativeness ratio") != std::string::npos);
  CHECK(page.find("c* = " + six(r.main.level.c) + " &nbsp;") == std::string::npos);
  CHECK(reports::roa_brief(doc).find("(c* = —, ") != std::string::npos);
}

TEST_CASE("roa report: the slice map fills each sample's cell with its label's colour, counts in the legend", "[reports][roa]") {
  const roa::RegionSweepResult& r = small_sweep("roa_report_sweep_cells");
  REQUIRE(r.summarised());
  json doc = reports::roa_json(r.main, r.variants, r.comparison);
  const fs::path cells = fresh_dir("roa_report_cells"), dots = fresh_dir("roa_report_dots");
  reports::write_roa_report(cells.string(), doc);
  reports::write_roa_report(dots.string(), doc, true);
  const std::string pc = read_file(cells / "roa.html"), pd = read_file(dots / "roa.html");
  std::int64_t drawn = 0;
  for (const auto& [label, count] : r.main.labels) {
    INFO(label);
    // the legend entry (gnuplot's SVG text) names the label and its count, in both styles
    const std::string entry = label + " (" + std::to_string(count) + ")";
    CHECK(pc.find(">" + entry + "<") != std::string::npos);
    CHECK(pd.find(">" + entry + "<") != std::string::npos);
    drawn += count;
  }
  CHECK(drawn == 9);
  // A converged sample's cell is a filled polygon in the label's colour mixed with white
  // (#1b9e77 → rgb(130, 202, 180)), one per sample and the legend's swatch; dots have no such fill.
  if (r.main.labels.count("converged")) {
    const std::int64_t n = r.main.labels.at("converged");
    CHECK(vff::test::count(pc, "fill = 'rgb(130, 202, 180)' points") == static_cast<std::size_t>(n) + 1);
    CHECK(vff::test::count(pd, "rgb(130, 202, 180)") == 0);
  }
  CHECK(pc.find("Grid cells (one per sample) coloured by label") != std::string::npos);
  CHECK(pd.find("Samples coloured by label") != std::string::npos);

  // The proven set: outlined when it covers cells, else the caption says it is too small.
  const bool has_proven = doc["regions"]["proven"].is_object();
  if (has_proven && doc["regions"]["proven"]["inside"] == 0)
    CHECK(pc.find("too small to draw") != std::string::npos);
  doc["regions"]["proven"] = doc["regions"]["converged"];  // a proven set with cells to draw
  if (!doc["estimator"].is_object()) doc["estimator"] = json::object();
  doc["estimator"]["proven"] = {{"c_lo", 0.25}};
  const fs::path withp = fresh_dir("roa_report_proven");
  reports::write_roa_report(withp.string(), doc);
  const std::string pp = read_file(withp / "roa.html");
  if (doc["regions"]["converged"]["inside"].get<std::int64_t>() > 0) {
    CHECK(pp.find("proven: E(g_ee(0)) &lt; c_lo = 0.25") != std::string::npos);
    CHECK(pp.find("too small to draw") == std::string::npos);
  }
}
