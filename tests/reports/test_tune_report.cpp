// tune.html of `vff tune` (reports/tune_report.hpp) from a synthetic tune.json document:
// the page is written, self-contained, with the Ipopt status line, the gain table, the
// certificate verdicts and every figure.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "html.hpp"
#include "support/page.hpp"
#include "support/process.hpp"
#include "tune_report.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff::reports;
using namespace vff::test;

namespace {
constexpr int kSamples = 200;
constexpr int kIterations = 12;

json tune_doc() {
  json history = json::array();
  for (int k = 0; k < kIterations; ++k)
    history.push_back({{"iter", k}, {"objective", 2.0 * std::exp(-0.3 * k)}, {"restoration", k == 5}});
  return {{"schema", "vff.tune/1"},
          {"scenario", {{"name", "paper_fig4"}}},
          {"ipopt", {{"name", "Solve_Succeeded"}, {"meaning", "optimal within tolerance"}, {"success", true}}},
          {"iterations", kIterations},
          {"free_gains", {"k_F", "alpha"}},
          {"gains_before", {3.0, 1.0}},
          {"gains_after", {4.5, 2.25}},
          {"before", {{"objective", 2.0}, {"constraints", {-0.5}}, {"peak_tau_Nm", {120.0, 80.0, 40.0}}}},
          {"after", {{"objective", 0.125}, {"constraints", {-0.25}}, {"peak_tau_Nm", {150.0, 90.0, 45.0}}}},
          {"gradient_check", {{"max_relative_error", 3e-7}}},
          {"certificates",
           {{"before_pass", false},
            {"after_pass", false},
            {"checks", {{{"id", "budget_closure"}, {"title", "Budget closure"}, {"before", "pass"}, {"after", "pass"}},
                        {{"id", "identity"}, {"title", "Theorem 1's identity"}, {"before", "fail"}, {"after", "fail"}}}}}},
          {"history", history}};
}

json tune_series(double rate) {
  std::vector<double> t, ec, ee, fn;
  for (int i = 0; i < kSamples; ++i) {
    t.push_back(i * 0.005);
    ec.push_back(0.3 * std::exp(-rate * t.back()) + 1e-9);
    ee.push_back(0.5 * std::exp(-2 * rate * t.back()) + 1e-9);
    fn.push_back(i < kSamples / 4 ? 0.0 : 36.8 * (1 - std::exp(-rate * t.back())));
  }
  return {{"t", t}, {"e_c", ec}, {"e_e", ee}, {"f_n", fn}};
}
}  // namespace

TEST_CASE("tune report: the page is written, self-contained, with the status line, gains and verdicts", "[report][tune]") {
  const fs::path dir = fresh_dir("report_tune");
  write_tune_report(dir.string(), tune_doc(), tune_series(3.0), tune_series(6.0));
  REQUIRE(fs::exists(dir / "tune.html"));
  const std::string page = read_file(dir / "tune.html");

  CHECK(page.find("<h1>vff tune: paper_fig4</h1>") != std::string::npos);
  CHECK(page.find("Ipopt: <b>Solve_Succeeded</b> — optimal within tolerance, after 12 iterations; objective 2 → 0.125") !=
        std::string::npos);
  // the gain table: one row per free gain, before and after
  CHECK(page.find("<th>gain</th><th>before</th><th>after</th>") != std::string::npos);
  CHECK(page.find("<td>k_F</td><td>3</td><td>4.5</td>") != std::string::npos);
  CHECK(page.find("<td>alpha</td><td>1</td><td>2.25</td>") != std::string::npos);
  CHECK(page.find("150, 90, 45") != std::string::npos);  // peak torques after
  CHECK(page.find("<td>Theorem 1&#39;s identity</td><td>fail</td><td>fail</td>") != std::string::npos);

  const auto svgs = svg_elements(page);
  REQUIRE(svgs.size() == static_cast<std::size_t>(kTuneFigureCount));
  for (std::size_t i = 0; i < svgs.size(); ++i) {
    INFO("figure " << i);
    CHECK(longest_data_path(svgs[i]) > 0);
  }
  INFO("not self-contained: " << not_self_contained(page));
  CHECK(not_self_contained(page).empty());
  CHECK(page.rfind("<!DOCTYPE html>", 0) == 0);
  // only the page is left: the figures' temporary directories are gone
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.path().filename() != "tune.html";
  CHECK(entries == 0);
}
