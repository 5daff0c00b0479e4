#include "margins_report.hpp"

#include <algorithm>
#include <filesystem>

#include "document_access.hpp"
#include "figure.hpp"
#include "html.hpp"
#include "output.hpp"

namespace vff::reports {

namespace {
using json = nlohmann::json;
using namespace doc;
using html::Cell;
namespace fs = std::filesystem;

/// What the criterion's quantity is, as the figure's y label says it.
std::string metric_label(const std::string& criterion) {
  if (criterion == "converged") return "max(|e_c|, |e_e|, |λ − λ_d|) at T";
  if (criterion == "contact") return "separations after the first impact";
  return "failing checks";
}

std::string with_unit(const json& p) {
  const std::string u = text(at(p, "unit"));
  return text(at(p, "name")) + (u == kDash || u.empty() ? "" : " [" + u + "]");
}

Figure parameter_figure(const json& d, const json& p) {
  const std::string criterion = text(at(d, "criterion"));
  Figure f;
  f.title = gnuplot_literal(text(at(p, "name")));
  f.x.label = gnuplot_literal(with_unit(p));
  f.x.log = text(at(p, "spacing")) == "log";
  f.y.label = metric_label(criterion);
  f.y.log = criterion == "converged";
  f.width = 520;
  f.height = 300;
  Series pass = make_series("passes", {}, {}, Style::points), fail = make_series("fails", {}, {}, Style::open_points);
  pass.color = "#1b7837";
  fail.color = "#c51b7d";
  std::vector<double> xs;
  for (const json& e : array(p, "evaluations")) {
    const double x = number(at(e, "value"));
    const double y = number(at(e, "metric"));
    if (text(at(e, "label")).rfind("failed:", 0) == 0) f.markers.push_back({x, "run ended in a failure event", "#999999"});
    Series& s = at(e, "pass") == true ? pass : fail;
    s.x.push_back(x);
    s.y.push_back(y);
    xs.push_back(x);
  }
  f.series.push_back(pass);
  f.series.push_back(fail);
  if (criterion == "converged" && !xs.empty()) {
    const double tol = number(at(d, "tolerance"));
    auto [lo, hi] = std::minmax_element(xs.begin(), xs.end());
    f.series.push_back(make_series("tolerance", {*lo, *hi}, {tol, tol}, Style::dashed));
  }
  // The bracket [margin, first failing]: the boundary lies inside it (the bisection's last bracket).
  if (at(p, "margin").is_number() && at(p, "first_failing").is_number()) {
    const double a = number(at(p, "margin")), b = number(at(p, "first_failing"));
    f.shaded.push_back({std::min(a, b), std::max(a, b), "bracket of the boundary", "#f4e3c1"});
  }
  if (at(p, "margin").is_number()) f.markers.push_back({number(at(p, "margin")), "margin", "#1b7837"});
  if (at(p, "first_failing").is_number()) f.markers.push_back({number(at(p, "first_failing")), "first failing", "#c51b7d"});
  f.legend = Legend::outside_right;
  return f;
}

std::string status_cell(const json& p) {
  const std::string s = text(at(p, "status"));
  if (s == "bracketed") return "<span class=\"badge pass\">bracketed</span>";
  if (s == "passes_whole_range") return "<span class=\"badge pass\">no failure in range</span>";
  return "<span class=\"badge fail\">fails at start</span>";
}
}  // namespace

void write_margins_report(const std::string& out_dir, const json& d) {
  const std::string scenario = text(at(at(d, "scenario"), "name"));
  std::string body = "<header>\n<h1>Robustness margins: " + html::escape(scenario) + "</h1>\n";
  std::string crit = text(at(d, "criterion"));
  if (crit == "converged") crit += " (tolerance " + text(at(d, "tolerance")) + ")";
  if (crit == "certificate" && !array(d, "checks").empty()) {
    std::string c;
    for (const json& x : array(d, "checks")) c += (c.empty() ? "" : ", ") + text(x);
    crit += " (" + c + ")";
  }
  body += "<p class=\"meta\"><span>criterion " + html::escape(crit) + "</span><span>scan " + text(at(d, "scan")) +
          ", bisections " + text(at(d, "bisections")) + "</span><span>" + text(at(d, "evaluations")) +
          " runs</span><span>" + html::escape(text(at(d, "schema"))) + "</span></p>\n";
  body += "<p><b>What these numbers are:</b> " + html::escape(text(at(d, "claim"))) + ".</p>\n</header>\n";

  html::Table t;
  t.header = {"parameter", "range", "status", "margin (last pass)", "first failing", "why it fails", "residual it excites (∫|r| dt growth)"};
  for (const json& p : array(d, "parameters")) {
    const json& f = at(p, "failure");
    std::string why = f.is_object() ? text(at(f, "label")) + ": " + text(at(f, "reason")) : kDash;
    if (at(p, "non_monotone") == true) {
      std::string again;
      for (const json& v : array(p, "passes_again_at")) again += (again.empty() ? "" : ", ") + text(v);
      why += " (non-monotone: passes again at " + again + ")";
    }
    t.rows.push_back({Cell(with_unit(p)), Cell(text(at(p, "from")) + " → " + text(at(p, "to")) + " (" + text(at(p, "spacing")) + ")"),
                      Cell::raw(status_cell(p)), Cell(text(at(p, "margin"))), Cell(text(at(p, "first_failing"))), Cell(why),
                      Cell(f.is_object() && at(f, "growing_residual").is_string()
                                 ? text(at(f, "growing_residual")) + " (+" + text(at(f, "growth")) + ")"
                                 : kDash)});
  }
  t.caption = "Margins: for each parameter, from the range's start towards its end.";
  body += "<section id=\"margins\">\n<h2>1. Margins</h2>\n" + html::table(t) + "</section>\n";

  body += "<section id=\"figures\">\n<h2>2. The criterion against each parameter</h2>\n";
  int i = 0;
  for (const json& p : array(d, "parameters"))
    body += html::figure("margin-" + std::to_string(i++), render_svg(parameter_figure(d, p), out_dir),
                         html::escape(text(at(p, "description")) + ". Filled: passes; open: fails; grey lines: runs that "
                                      "ended in a failure event (their quantity is the last state's); coloured lines: the margin and the first failing value."));
  body += "</section>\n";
  body += "<footer>Written by vff from a vff.margins/1 document (margins.json); figures drawn by gnuplot. ";
  body += html::kSelfContainedNote;
  body += "</footer>\n";
  write_text((fs::path(out_dir) / "margins.html").string(), html::page("vff margins: " + scenario, body));
}

}  // namespace vff::reports
