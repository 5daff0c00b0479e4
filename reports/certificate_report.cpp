// report.html of `vff certify`: certificate + series JSON -> tables and gnuplot figures.
// Every accessor here tolerates absent keys, wrong types and nulls (shown as "—").
#include "certificate_report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "figure.hpp"
#include "html.hpp"
#include "output.hpp"

namespace vff::reports {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kDash = "—";
constexpr int kThetaZ = 5;  // e_c/e_e components: px, py, pz, wx, wy, wz
constexpr const char* kContactBand = "#d6d6d6";
constexpr const char* kFailBand = "#f3b4ae";
constexpr const char* kReference = "#7a7a7a";
constexpr std::size_t kInlineDataChars = 90;  // longer event data goes into a collapsible

// ---------------------------------------------------------------- JSON access
const json& at(const json& j, const char* key) {
  static const json null_value;
  if (!j.is_object()) return null_value;
  const auto it = j.find(key);
  return it == j.end() ? null_value : *it;
}

double number(const json& j) { return j.is_number() ? j.get<double>() : kNaN; }

std::string fmt(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "inf" : "−inf";
  char buf[48];
  if (v == std::floor(v) && std::fabs(v) < 1e7)
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else
    std::snprintf(buf, sizeof buf, "%.4g", v);
  std::string s = buf;
  if (!s.empty() && s[0] == '-') s.replace(0, 1, "−");
  return s;
}

std::string dump(const json& j, int indent = -1) {
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

/// Any JSON value as table text: null/absent "—", numbers formatted, strings as they are.
std::string text(const json& j) {
  if (j.is_null()) return kDash;
  if (j.is_string()) return j.get<std::string>();
  if (j.is_boolean()) return j.get<bool>() ? "yes" : "no";
  if (j.is_number_integer()) {  // counts are shown exactly
    const std::string s = j.dump();
    return s[0] == '-' ? "−" + s.substr(1) : s;
  }
  if (j.is_number()) return fmt(j.get<double>());
  return dump(j);
}

std::string str(const json& j, const char* key) { return text(at(j, key)); }

const json& array(const json& j, const char* key) {
  static const json empty = json::array();
  const json& a = at(j, key);
  return a.is_array() ? a : empty;
}

/// Column `key` of the series with exactly n entries (absent, null or non-numeric -> NaN).
std::vector<double> column(const json& s, const char* key, std::size_t n) {
  std::vector<double> out(n, kNaN);
  const json& a = array(s, key);
  for (std::size_t i = 0; i < n && i < a.size(); ++i) out[i] = number(a[i]);
  return out;
}

/// Component k of the vector-valued column `key` (rows of numbers), n entries.
std::vector<double> component(const json& s, const char* key, std::size_t k, std::size_t n) {
  std::vector<double> out(n, kNaN);
  const json& a = array(s, key);
  for (std::size_t i = 0; i < n && i < a.size(); ++i)
    if (a[i].is_array() && k < a[i].size()) out[i] = number(a[i][k]);
  return out;
}

std::vector<double> absolute(std::vector<double> v) {
  for (double& x : v) x = std::fabs(x);
  return v;
}

std::string mode_name(const json& m) {
  if (!m.is_number_integer()) return text(m);
  switch (m.get<int>()) {
    case 0: return "free";
    case 1: return "contact";
    case 2: return "free after contact";
    default: return std::to_string(m.get<int>());
  }
}

// ---------------------------------------------------------------- verdict words
std::string holds_class(const std::string& h) {
  if (h == "yes") return "pass";
  if (h == "no") return "fail";
  if (h == "partly") return "partly";
  if (h == "not applicable") return "na";
  return {};
}

std::string verdict_class(const std::string& v) {
  if (v == "pass") return "pass";
  if (v == "fail") return "fail";
  if (v == "not applicable") return "na";
  return {};
}

std::string badge(const std::string& word, const std::string& cls) {
  return "<span class=\"badge " + cls + "\">" + html::escape(word) + "</span>";
}

std::string upper(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return s;
}

std::string check_link(const std::string& id) {
  return "<a href=\"#check-" + html::anchor(id) + "\"><code>" + html::escape(id) + "</code></a>";
}

// ---------------------------------------------------------------- tables
std::string claims_table(const json& cert) {
  html::Table t;
  t.header = {"Claim of the paper", "Holds on this trajectory", "Where it holds, where it fails", "Checks"};
  for (const json& c : array(cert, "claims")) {
    const std::string holds = str(c, "holds");
    std::string links;
    for (const json& id : array(c, "checks")) links += (links.empty() ? "" : ", ") + check_link(text(id));
    t.rows.push_back({str(c, "claim"), html::Cell(holds, holds_class(holds)), str(c, "text"),
                      html::Cell::raw(links.empty() ? kDash : links)});
  }
  if (t.rows.empty()) t.rows.push_back({"(the certificate lists no claims)"});
  return html::table(t);
}

std::string checks_table(const json& cert) {
  html::Table t;
  t.header = {"ID", "Check", "Verdict", "Measured", "Tolerance", "Details"};
  for (const json& c : array(cert, "checks")) {
    const std::string id = str(c, "id");
    const std::string verdict = str(c, "verdict");
    const std::string reason = at(c, "reason").is_string() ? at(c, "reason").get<std::string>() : "";
    const std::string shown = reason.empty() ? verdict : verdict + " (" + reason + ")";
    const json& d = at(c, "details");
    const bool has_details = (d.is_object() || d.is_array()) ? !d.empty() : !d.is_null();
    t.rows.push_back({html::Cell::raw("<code>" + html::escape(id) + "</code>"), str(c, "title"),
                      html::Cell(shown, verdict_class(verdict)), html::Cell(str(c, "value"), "num"),
                      html::Cell(str(c, "tolerance"), "num"),
                      html::Cell::raw(has_details ? html::details("show", html::pre(dump(d, 2))) : kDash)});
    t.row_ids.push_back("check-" + html::anchor(id));
  }
  if (t.rows.empty()) t.rows.push_back({"—", "(the certificate lists no checks)"});
  return html::table(t);
}

std::string intervals_table(const json& cert) {
  html::Table t;
  t.header = {"t₀ [s]", "t₁ [s]", "Mode", "V̇ = −νᵀKν", "Max ratio", "Dominant residual term"};
  for (const json& iv : array(cert, "identity_intervals")) {
    const json& h = at(iv, "holds");
    const std::string word = h.is_boolean() ? (h.get<bool>() ? "holds" : "fails") : kDash;
    const std::string cls = h.is_boolean() ? (h.get<bool>() ? "pass" : "fail") : "";
    t.rows.push_back({html::Cell(str(iv, "t0"), "num"), html::Cell(str(iv, "t1"), "num"), str(iv, "mode"),
                      html::Cell(word, cls), html::Cell(str(iv, "max_ratio"), "num"),
                      html::Cell::raw("<code>" + html::escape(str(iv, "dominant")) + "</code>")});
  }
  if (t.rows.empty()) t.rows.push_back({"—", "—", "(no intervals in the certificate)"});
  return html::table(t);
}

std::string events_table(const json& cert) {
  html::Table t;
  t.header = {"t [s]", "Event", "Terminal", "Mode before → after", "V⁺ − V⁻ [1]", "Data"};
  for (const json& e : array(cert, "events")) {
    const json& data = at(e, "data");
    std::string data_html = kDash;
    if (!data.is_null() && !(data.is_object() && data.empty())) {
      const std::string compact = dump(data);
      data_html = compact.size() <= kInlineDataChars ? "<code>" + html::escape(compact) + "</code>"
                                                     : html::details("show", html::pre(dump(data, 2)));
    }
    t.rows.push_back({html::Cell(str(e, "t"), "num"), str(e, "kind"), str(e, "terminal"),
                      mode_name(at(e, "mode_before")) + " → " + mode_name(at(e, "mode_after")),
                      html::Cell(str(e, "V_jump"), "num"), html::Cell::raw(data_html)});
  }
  if (t.rows.empty()) t.rows.push_back({"—", "(no events)"});
  return html::table(t);
}

std::string integrator_table(const json& cert) {
  static const std::pair<const char*, const char*> kKnown[] = {
      {"method", "method"},
      {"rtol", "relative tolerance"},
      {"atol", "absolute tolerance"},
      {"steps", "steps"},
      {"rhs_evals", "right-hand-side evaluations"},
      {"rhs_evals_for_jacobian", "right-hand-side evaluations for the difference-quotient Jacobian"},
      {"jacobian_evals", "Jacobian evaluations"},
      {"root_function_evals", "root-function evaluations"},
      {"error_test_failures", "error-test failures"},
      {"nonlinear_iterations", "nonlinear iterations"},
      {"nonlinear_convergence_failures", "nonlinear convergence failures"},
      {"restarts", "restarts (after events)"},
      {"output_rows", "output rows"},
      {"wall_time_s", "wall time [s]"},
  };
  const json& integ = at(cert, "integrator");
  html::Table t;
  t.css_class = "compact";
  t.header = {"Quantity", "Value", "Key"};
  for (const auto& [key, label] : kKnown)
    t.rows.push_back({label, html::Cell(str(integ, key), "num"), html::Cell::raw("<code>" + std::string(key) + "</code>")});
  if (integ.is_object())
    for (auto it = integ.begin(); it != integ.end(); ++it) {
      bool known = false;
      for (const auto& k : kKnown) known = known || it.key() == k.first;
      if (!known)
        t.rows.push_back({it.key(), html::Cell(text(it.value()), "num"),
                          html::Cell::raw("<code>" + html::escape(it.key()) + "</code>")});
    }
  return html::table(t);
}

// ---------------------------------------------------------------- figures
struct TimeContext {
  std::vector<double> t;
  std::vector<VerticalMarker> impacts;
  std::vector<ShadedInterval> contact;
  std::vector<ShadedInterval> identity_fails;
};

TimeContext time_context(const json& cert, const json& series) {
  TimeContext c;
  c.t = column(series, "t", array(series, "t").size());
  const json& impacts = at(series, "impacts");
  if (impacts.is_array()) {
    for (const json& x : impacts) c.impacts.push_back({number(x), "impact", "#444444"});
  } else {  // fall back on the certificate's events
    for (const json& e : array(cert, "events"))
      if (str(e, "kind").find("impact") != std::string::npos) c.impacts.push_back({number(at(e, "t")), "impact", "#444444"});
  }
  const json& phases = at(cert, "phases");
  if (phases.is_array()) {
    for (const json& p : phases)
      if (str(p, "mode") == "contact")
        c.contact.push_back({number(at(p, "t0")), number(at(p, "t1")), "contact phase", kContactBand});
  } else {  // fall back on the series' mode column: runs of mode 1
    const std::vector<double> mode = column(series, "mode", c.t.size());
    for (std::size_t i = 0; i < mode.size();) {
      if (mode[i] != 1.0) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j + 1 < mode.size() && mode[j + 1] == 1.0) ++j;
      c.contact.push_back({c.t[i], c.t[j], "contact phase", kContactBand});
      i = j + 1;
    }
  }
  for (const json& iv : array(cert, "identity_intervals"))
    if (at(iv, "holds").is_boolean() && !at(iv, "holds").get<bool>())
      c.identity_fails.push_back({number(at(iv, "t0")), number(at(iv, "t1")), "identity fails", kFailBand});
  return c;
}

Figure time_figure(const TimeContext& c, std::string title, std::string y_label, bool log_y, bool shade_contact) {
  Figure f;
  f.title = std::move(title);
  f.x.label = "t [s]";
  f.y.label = std::move(y_label);
  f.y.log = log_y;
  f.markers = c.impacts;
  if (shade_contact) f.shaded = c.contact;
  return f;
}

/// e_c or e_e as the paper's Figs. 5 and 6 show them: x, y translation and z rotation.
Figure error_figure(const TimeContext& c, const json& series, const char* key, const std::string& title,
                    const std::string& sub) {
  const std::size_t n = c.t.size();
  Figure f = time_figure(c, title, std::string(key) + "   (p [m], e_R [1])", false, true);
  f.series.push_back(make_series("p_{" + sub + ",x} [m]", c.t, component(series, key, 0, n)));
  f.series.push_back(make_series("p_{" + sub + ",y} [m]", c.t, component(series, key, 1, n)));
  f.series.push_back(make_series("e_{R,z}(R_{" + sub + "}) [1]", c.t, component(series, key, kThetaZ, n)));
  return f;
}

Figure features_figure(const json& series) {
  Figure f;
  f.title = "Image-plane feature paths";
  f.x.label = "u [image units]";
  f.y.label = "v [image units] (downwards)";
  f.y.reversed = true;
  f.equal_axes = true;
  f.legend = Legend::outside_right;
  f.height = 480;
  const json& est = array(series, "features_est");
  std::size_t m = 0;
  for (const json& row : est) m = std::max(m, row.is_array() ? row.size() : std::size_t{0});
  for (std::size_t i = 0; i < m; ++i) {
    Series path;
    path.name = "estimate of f_" + std::to_string(i + 1);
    for (const json& row : est) {
      const json& p = row.is_array() && i < row.size() ? row[i] : json();
      path.x.push_back(p.is_array() && !p.empty() ? number(p[0]) : kNaN);
      path.y.push_back(p.is_array() && p.size() > 1 ? number(p[1]) : kNaN);
    }
    f.series.push_back(std::move(path));
  }
  if (!est.empty() && est[0].is_array()) {
    Series start;
    start.name = "estimate at the first sample";
    start.style = Style::open_points;
    start.color = kReference;
    start.width = 2.2;
    for (const json& p : est[0]) {
      start.x.push_back(p.is_array() && !p.empty() ? number(p[0]) : kNaN);
      start.y.push_back(p.is_array() && p.size() > 1 ? number(p[1]) : kNaN);
    }
    f.series.push_back(std::move(start));
  }
  Series truth;
  truth.name = "true features";
  truth.style = Style::points;
  truth.color = "#000000";
  truth.width = 2.4;
  for (const json& p : array(series, "features_true")) {
    truth.x.push_back(p.is_array() && !p.empty() ? number(p[0]) : kNaN);
    truth.y.push_back(p.is_array() && p.size() > 1 ? number(p[1]) : kNaN);
  }
  f.series.push_back(std::move(truth));
  return f;
}

struct Drawn {
  std::string id;
  Figure figure;
  std::string caption_html;
};

std::vector<Drawn> figures(const json& cert, const json& series) {
  const TimeContext c = time_context(cert, series);
  const std::size_t n = c.t.size();
  std::vector<Drawn> out;

  out.push_back({"fig-e-c", error_figure(c, series, "e_c", "Control error e_c (paper Fig. 5)", "ec"),
                 "<b>Control error e<sub>c</sub></b> (the paper's Fig. 5): translation x, y [m] and the z component "
                 "of e<sub>R</sub>(R<sub>ec</sub>) = vee(sk R<sub>ec</sub>) [1]; the paper plots ξθ<sub>z</sub>, "
                 "which e<sub>R,z</sub> equals to first order (sin θ<sub>z</sub> for a rotation about z). "
                 "Dashed lines: impacts; grey: contact phases."});
  out.push_back({"fig-e-e", error_figure(c, series, "e_e", "Estimation error e_e (paper Fig. 6)", "ee"),
                 "<b>Estimation error e<sub>e</sub></b> (the paper's Fig. 6) between the observer's ḡ<sub>co</sub> "
                 "and the true g<sub>co</sub>; components as in Fig. 5."});

  Figure force = time_figure(c, "Contact force (paper Fig. 7)", "λ [generalised]", false, true);
  force.series.push_back(make_series("λ", c.t, column(series, "lambda", n)));
  Series fn = make_series("f_n [N] (right axis)", c.t, column(series, "f_n", n), Style::dashed);
  fn.second_axis = true;
  force.series.push_back(std::move(fn));
  force.y2.label = "f_n [N]";
  out.push_back({"fig-force", std::move(force),
                 "<b>Contact force</b> (the paper's Fig. 7): the generalised multiplier λ (left axis, the paper's "
                 "λ) and the Cartesian normal force f<sub>n</sub> = λ / |∇φ| [N] (right axis). Dashed vertical "
                 "lines: impacts."});

  Figure v = time_figure(c, "Lyapunov function V(t)", "V [1]", true, true);
  v.series.push_back(make_series("V", c.t, column(series, "V", n)));
  out.push_back({"fig-V", std::move(v),
                 "<b>V(t)</b> (MODEL.md (29)) on a logarithmic axis; it may jump at impacts (jumps in the events "
                 "table). Values ≤ 0 cannot be drawn on this axis and leave gaps."});

  const std::vector<double> vdot = column(series, "Vdot", n), nuknu = column(series, "nuKnu", n);
  std::vector<double> minus_nuknu(n), gap(n);
  for (std::size_t i = 0; i < n; ++i) {
    minus_nuknu[i] = -nuknu[i];
    gap[i] = std::fabs(vdot[i] + nuknu[i]);
  }
  Figure rate = time_figure(c, "V̇ against −ν^TKν", "rate [1/s]", false, true);
  rate.series.push_back(make_series("V̇", c.t, vdot));
  rate.series.push_back(make_series("−ν^TKν", c.t, minus_nuknu, Style::dashed));
  out.push_back({"fig-Vdot", std::move(rate),
                 "<b>V̇ and −νᵀKν.</b> Theorem 1 claims V̇ = −νᵀKν; the two curves coincide where it holds."});

  Figure id = time_figure(c, "Identity residual |V̇ + ν^TKν|", "[1/s]", true, false);
  id.shaded = c.identity_fails;
  id.series.push_back(make_series("|V̇ + ν^TKν|", c.t, gap));
  Series ref = make_series("ν^TKν (scale)", c.t, nuknu, Style::dashed);
  ref.color = kReference;
  id.series.push_back(std::move(ref));
  out.push_back({"fig-identity", std::move(id),
                 "<b>Identity residual |V̇ + νᵀKν|</b> against the dissipation νᵀKν itself, log axis. Red bands: "
                 "the intervals where the certificate finds the identity violated (table above)."});

  Figure budget = time_figure(c, "Residual budget of V̇", "|r| [1/s]", true, true);
  for (const char* key : {"r_est", "r_feas", "r_free", "r_w", "r_model"}) {
    const std::string k = key;
    budget.series.push_back(make_series("|r_{" + k.substr(2) + "}|", c.t, absolute(column(series, key, n))));
  }
  Series scale = make_series("ν^TKν (scale)", c.t, nuknu, Style::dashed);
  scale.color = kReference;
  budget.series.push_back(std::move(scale));
  budget.legend = Legend::outside_right;
  out.push_back({"fig-budget", std::move(budget),
                 "<b>Residual budget</b> V̇ = −νᵀKν + r<sub>est</sub> + r<sub>feas</sub> + r<sub>free</sub> + "
                 "r<sub>w</sub> + r<sub>model</sub> (MODEL.md §8): magnitude of each term, log axis, with νᵀKν for "
                 "scale. Grey: contact phases; dashed vertical lines: impacts. A term that is zero throughout "
                 "cannot be drawn on a log axis and is named under the plot."});

  out.push_back({"fig-features", features_figure(series),
                 "<b>Image plane.</b> True features (filled) and the paths of the estimated features "
                 "f(ḡ<sub>co</sub>) (lines, open circles at the first sample), in image coordinates "
                 "(focal length units), equal scales on both axes."});
  return out;
}

// ---------------------------------------------------------------- page
std::string header(const json& cert) {
  const std::string name = str(cert, "name");
  const std::string loop = str(cert, "loop");
  const std::string outcome = str(cert, "outcome");
  const std::string verdict = str(cert, "verdict");
  std::string out = "<header>\n<h1>Passivity certificate: " + html::escape(name) + "</h1>\n";
  std::string loop_text = "loop " + loop;
  if (loop == "A") loop_text += " (the paper's closed loop as printed)";
  if (loop == "B") loop_text += " (physical loop: plant, contact, camera, estimator, controller)";
  out += "<p class=\"meta\"><span>" + html::escape(loop_text) + "</span><span>seed " + html::escape(str(cert, "seed")) +
         "</span><span>vff " + html::escape(str(cert, "vff_version")) + "</span><span>wall time " +
         html::escape(str(cert, "wall_time_s")) + " s</span><span>" + html::escape(str(cert, "schema")) +
         "</span></p>\n";
  const std::string outcome_cls = outcome == "finished" ? "pass" : outcome.rfind("failed", 0) == 0 ? "fail" : "na";
  out += "<p class=\"verdict-line\">Overall verdict: " + badge(upper(verdict), verdict_class(verdict)) +
         " &nbsp; Run outcome: " + badge(outcome, outcome_cls) + "</p>\n";
  int yes = 0, no = 0, partly = 0, na = 0;
  for (const json& c : array(cert, "claims")) {
    const std::string h = str(c, "holds");
    yes += h == "yes";
    no += h == "no";
    partly += h == "partly";
    na += h == "not applicable";
  }
  const auto phrase = [](int n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
  };
  out += "<p>Of the paper's claims checked on this trajectory: " + phrase(yes, "holds", "hold") + ", " +
         phrase(partly, "holds partly", "hold partly") + ", " + phrase(no, "does not hold", "do not hold") + ", " +
         phrase(na, "is not applicable", "are not applicable") + ".</p>\n";
  out += "<nav><a href=\"#claims\">Claims</a><a href=\"#checks\">Checks</a><a href=\"#identity\">Identity "
         "intervals</a><a href=\"#figures\">Figures</a><a href=\"#events\">Events</a><a "
         "href=\"#integrator\">Integrator</a><a href=\"#scenario\">Scenario</a></nav>\n</header>\n";
  return out;
}

}  // namespace

void write_certificate_report(const std::string& out_dir, const json& certificate, const json& series) {
  ensure_directory(out_dir);

  std::string body = header(certificate);
  body += "<section id=\"claims\">\n<h2>1. Which of the paper's claims hold on this trajectory</h2>\n";
  body += claims_table(certificate) + "</section>\n";
  body += "<section id=\"checks\">\n<h2>2. Checks (MODEL.md §8)</h2>\n" + checks_table(certificate) + "</section>\n";
  body += "<section id=\"identity\">\n<h2>3. Theorem 1's identity V̇ = −νᵀKν, interval by interval</h2>\n";
  body += "<p>Each interval is a maximal stretch of output points on which the identity holds, or fails, to the "
          "tolerance of the identity check; the dominant term is the residual r<sub>*</sub> of largest magnitude "
          "there.</p>\n";
  body += intervals_table(certificate) + "</section>\n";

  body += "<section id=\"figures\">\n<h2>4. Figures</h2>\n";
  for (const Drawn& d : figures(certificate, series))
    body += html::figure(d.id, render_svg(d.figure, out_dir), d.caption_html);
  body += "</section>\n";

  body += "<section id=\"events\">\n<h2>5. Events</h2>\n" + events_table(certificate) + "</section>\n";
  body += "<section id=\"integrator\">\n<h2>6. Integrator statistics</h2>\n" + integrator_table(certificate) +
          "</section>\n";
  body += "<section id=\"scenario\">\n<h2>7. Scenario</h2>\n";
  body += html::details("Completed scenario (every key, defaults filled in; rerun it to reproduce this report)",
                        html::pre(dump(at(certificate, "scenario"), 2)));
  body += "</section>\n";
  body += "<footer>Written by vff " + html::escape(str(certificate, "vff_version")) +
          " from a " + html::escape(str(certificate, "schema")) +
          " document; figures drawn by gnuplot. Self-contained: no scripts, no external resources.</footer>\n";

  const std::string page = html::page("vff certificate: " + str(certificate, "name"), body);
  write_text((fs::path(out_dir) / "report.html").string(), page);
}

}  // namespace vff::reports
