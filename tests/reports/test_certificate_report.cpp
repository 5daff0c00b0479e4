// report.html of `vff certify` (reports/certificate_report.hpp) from synthetic documents:
// every figure inline, every claim listed, nothing to fetch, robust to broken input.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "certificate_figures.hpp"
#include "certificate_report.hpp"
#include "html.hpp"
#include "reports/synthetic.hpp"
#include "support/page.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff::reports;
using namespace vff::test;

TEST_CASE("certificate report: every figure inline, every claim listed, nothing to fetch", "[report]") {
  const fs::path dir = fresh_dir("report_certificate");
  const json cert = synthetic_certificate();
  write_certificate_report(dir.string(), cert, synthetic_series());
  REQUIRE(fs::exists(dir / "report.html"));
  const std::string page = read_file(dir / "report.html");

  const auto svgs = svg_elements(page);
  REQUIRE(svgs.size() == static_cast<std::size_t>(kCertificateFigureCount));
  for (std::size_t i = 0; i < svgs.size(); ++i) {
    INFO("figure " << i);
    CHECK(longest_data_path(svgs[i]) > kMinCurveChars);
  }
  CHECK(page.find("<?xml") == std::string::npos);
  CHECK(page.find("<!DOCTYPE svg") == std::string::npos);

  // The verdict table comes first and names every claim with its verdict word.
  const auto claims_at = page.find("id=\"claims\"");
  const auto checks_at = page.find("id=\"checks\"");
  REQUIRE(claims_at != std::string::npos);
  REQUIRE(checks_at != std::string::npos);
  CHECK(claims_at < checks_at);
  CHECK(checks_at < page.find("<svg"));
  const std::string claims = page.substr(claims_at, checks_at - claims_at);
  for (const json& c : cert["claims"]) {
    INFO(c["claim"].get<std::string>());
    CHECK(claims.find(html::escape(c["claim"].get<std::string>())) != std::string::npos);
    const std::string holds_cell = std::string(">").append(c["holds"].get<std::string>()).append("</td>");
    CHECK(claims.find(holds_cell) != std::string::npos);
    CHECK(claims.find(html::escape(c["text"].get<std::string>())) != std::string::npos);
  }
  for (const json& c : cert["checks"]) {
    const std::string id = c["id"].get<std::string>();
    CHECK(page.find("id=\"check-" + id + "\"") != std::string::npos);  // the claims link here
  }
  CHECK(page.find("not applicable (loop B)") != std::string::npos);
  CHECK(page.find("Overall verdict: <span class=\"badge fail\">FAIL</span>") != std::string::npos);
  CHECK(page.find("paper_fig4") != std::string::npos);
  CHECK(page.find("<details>") != std::string::npos);          // the completed scenario
  CHECK(page.find("&quot;lambda_d&quot;") != std::string::npos);
  CHECK(page.find("r_free") != std::string::npos);             // an identity interval's dominant term
  CHECK(page.find("root-function evaluations") != std::string::npos);
  CHECK(page.find("impulse_Ns") != std::string::npos);         // the event's data

  // Self-contained: one inline script (the figures' read-out and zoom), no src=, no links out
  // of the page, no URL but namespaces.
  CHECK(count(page, "<script") == 1);
  INFO("not self-contained: " << not_self_contained(page));
  CHECK(not_self_contained(page).empty());
  CHECK(count(page, " data-vff-plot=") == static_cast<std::size_t>(kCertificateFigureCount));
  CHECK(attribute_values(page, "src").empty());
  for (const std::string& href : attribute_values(page, "href")) {
    INFO("href=" << href);
    CHECK(href.rfind('#', 0) == 0);
  }
  for (const std::string& h : attribute_values(page, "xlink:href")) {
    INFO("xlink:href=" << h);
    CHECK(h.rfind('#', 0) == 0);
  }
  const auto refs = network_references(page);
  INFO("first network reference: " << (refs.empty() ? std::string() : refs.front()));
  CHECK(refs.empty());

  // Deterministic: the same documents give the same page, byte for byte.
  const fs::path again = fresh_dir("report_certificate_again");
  write_certificate_report(again.string(), cert, synthetic_series());
  CHECK(read_file(again / "report.html") == page);

  // Only the page is left: the figures' temporary directories are gone.
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.path().filename() != "report.html";
  CHECK(entries == 0);
}

TEST_CASE("certificate report: absent keys, wrong types, nulls and short columns do not crash", "[report]") {
  const fs::path dir = fresh_dir("report_certificate_sparse");
  json cert = {{"schema", "vff.certificate/1"}, {"claims", 5}, {"checks", json::array({{{"id", nullptr}}})}};
  json series = {{"t", {0.0, 0.5, 1.0}},
                 {"e_c", {{0.1, 0.2}, nullptr, "x"}},
                 {"V", {1.0, nullptr}},
                 {"features_est", {{{0.1}}, 3}},
                 {"impacts", "none"}};
  REQUIRE_NOTHROW(write_certificate_report(dir.string(), cert, series));
  const std::string page = read_file(dir / "report.html");
  CHECK(svg_elements(page).size() == static_cast<std::size_t>(kCertificateFigureCount));
  CHECK(page.find("(the certificate lists no claims)") != std::string::npos);
  CHECK(page.find("no finite data to plot") != std::string::npos);

  const fs::path dir2 = fresh_dir("report_certificate_empty");
  REQUIRE_NOTHROW(write_certificate_report(dir2.string(), json(), json()));
  CHECK(svg_elements(read_file(dir2 / "report.html")).size() == static_cast<std::size_t>(kCertificateFigureCount));
}

TEST_CASE("certificate report: identity intervals show the certificate's status, holds / fails / not assessed",
          "[report]") {
  // An interval below the floor has holds = false and assessed = false; the page showed it as
  // "fails" (it re-derived the verdict from holds). It must show the status vff wrote.
  const fs::path dir = fresh_dir("report_certificate_status");
  const json cert = synthetic_certificate();
  write_certificate_report(dir.string(), cert, synthetic_series());
  const std::string page = read_file(dir / "report.html");
  const auto from = page.find("id=\"identity\""), to = page.find("id=\"figures\"");
  REQUIRE(from != std::string::npos);
  REQUIRE(to != std::string::npos);
  const std::string section = page.substr(from, to - from);
  const auto count = [&](const std::string& needle) {
    std::size_t n = 0;
    for (auto at = section.find(needle); at != std::string::npos; at = section.find(needle, at + 1)) ++n;
    return n;
  };
  std::size_t fails = 0, holds = 0, unassessed = 0;
  for (const json& iv : cert["identity_intervals"]) {
    const std::string s = iv["status"].get<std::string>();
    fails += s == "fails";
    holds += s == "holds";
    unassessed += s == "not assessed";
  }
  REQUIRE(unassessed == 1);
  CHECK(count("<td class=\"fail\">fails</td>") == fails);
  CHECK(count("<td class=\"pass\">holds</td>") == holds);
  CHECK(count("<td class=\"na\">not assessed</td>") == unassessed);

  // A document without a status shows a dash, not a verdict guessed from holds.
  json old = cert;
  for (json& iv : old["identity_intervals"]) iv.erase("status");
  const fs::path dir2 = fresh_dir("report_certificate_status_absent");
  write_certificate_report(dir2.string(), old, synthetic_series());
  const std::string page2 = read_file(dir2 / "report.html");
  const std::string section2 = page2.substr(page2.find("id=\"identity\""), page2.find("id=\"figures\"") - page2.find("id=\"identity\""));
  CHECK(section2.find(">fails</td>") == std::string::npos);
  CHECK(section2.find(">holds</td>") == std::string::npos);
}

TEST_CASE("certificate report: a spatial arm's error figures show all six components, the planar arm's three",
          "[report]") {
  json cert = synthetic_certificate();
  const json series = synthetic_series();
  const auto error_series = [&](const json& c) {
    std::vector<std::string> names;
    for (const CertificateFigure& f : certificate_figures(c, series))
      if (f.id == "fig-e-c")
        for (const Series& s : f.figure.series) names.push_back(s.name);
    return names;
  };
  CHECK(error_series(cert) == std::vector<std::string>{"p_{ec,x} [m]", "p_{ec,y} [m]", "e_{R,z}(R_{ec}) [1]"});
  cert["scenario"]["robot"]["kind"] = "urdf";
  CHECK(error_series(cert) == std::vector<std::string>{"p_{ec,x} [m]", "p_{ec,y} [m]", "p_{ec,z} [m]",
                                                       "e_{R,x}(R_{ec}) [1]", "e_{R,y}(R_{ec}) [1]",
                                                       "e_{R,z}(R_{ec}) [1]"});
}

TEST_CASE("certificate figures: an arm with limits gets its torque, position-margin and speed figures",
          "[report]") {
  const json cert = synthetic_certificate();
  json series = synthetic_series();
  const std::size_t rows = series["t"].size();
  CHECK(certificate_figures(cert, series).size() == static_cast<std::size_t>(kCertificateFigureCount));
  // Two joints: the first with every limit, the second with no velocity limit.
  json tau = json::array(), q = json::array(), qd = json::array();
  for (std::size_t i = 0; i < rows; ++i) {
    const double t = series["t"][i].get<double>();
    tau.push_back({80.0 * std::cos(t), -10.0 * t});
    q.push_back({0.5 * t, -1.0});
    qd.push_back({1.5 * std::sin(t), 0.2});
  }
  series["tau"] = tau;
  series["q"] = q;
  series["qd"] = qd;
  series["joint_limits"] = {{{"lower", -2.0}, {"upper", 1.0}, {"velocity", 2.0}, {"effort", 40.0}},
                            {{"lower", -3.0}, {"upper", nullptr}, {"velocity", nullptr}, {"effort", 20.0}}};
  const std::vector<CertificateFigure> figs = certificate_figures(cert, series);
  REQUIRE(figs.size() == static_cast<std::size_t>(kCertificateFigureCount + kJointFigureCount));
  auto find = [&](const std::string& id) -> const CertificateFigure& {
    for (const CertificateFigure& f : figs)
      if (f.id == id) return f;
    FAIL("no figure " << id);
    return figs.front();
  };
  const std::size_t k = rows / 3;
  const double t = series["t"][k].get<double>();
  const CertificateFigure& torque = find("fig-torques");
  REQUIRE(torque.figure.series.size() >= 2);
  CHECK(torque.figure.series[0].y[k] == Approx(80.0 * std::cos(t) / 40.0));  // τ_1 / effort_1
  CHECK(torque.figure.series[1].y[k] == Approx(-10.0 * t / 20.0));
  const CertificateFigure& margin = find("fig-joint-margins");
  CHECK(margin.figure.series[0].y[k] == Approx(std::min(0.5 * t + 2.0, 1.0 - 0.5 * t)));  // the nearer limit
  CHECK(margin.figure.series[1].y[k] == Approx(-1.0 + 3.0));                              // lower only
  const CertificateFigure& speed = find("fig-joint-speeds");
  CHECK(speed.figure.series[0].y[k] == Approx(std::abs(1.5 * std::sin(t)) / 2.0));
  CHECK(speed.figure.series[0].name == "q̇_1");
  CHECK(speed.figure.series[1].name == "velocity limit");  // joint 2 has none: not drawn …
  CHECK(speed.caption_html.find("without a velocity limit (not drawn): 2.") != std::string::npos);  // … but named
  CHECK(torque.caption_html.find("report") != std::string::npos);
  series["saturate_torque"] = true;
  for (const CertificateFigure& f : certificate_figures(cert, series))
    if (f.id == "fig-torques") CHECK(f.caption_html.find("r<sub>sat</sub>") != std::string::npos);

  // The page draws them all.
  const fs::path dir = fresh_dir("report_certificate_joints");
  write_certificate_report(dir.string(), cert, series);
  CHECK(svg_elements(read_file(dir / "report.html")).size() ==
        static_cast<std::size_t>(kCertificateFigureCount + kJointFigureCount));
}
