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

#include "certificate_figures.hpp"
#include "document_access.hpp"
#include "html.hpp"
#include "output.hpp"

namespace vff::reports {
namespace {

using namespace doc;
namespace fs = std::filesystem;

constexpr std::size_t kInlineDataChars = 90;  // longer event data goes into a collapsible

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
  if (h == "not applicable" || h == "not assessed") return "na";
  return {};
}

std::string verdict_class(const std::string& v) {
  if (v == "pass") return "pass";
  if (v == "fail") return "fail";
  if (v == "not applicable" || v == "not assessed") return "na";
  return {};
}

/// The identity interval's three-way verdict as certificate.json states it ("holds",
/// "fails", "not assessed"): shown as written, never re-derived from holds/assessed.
std::string interval_class(const std::string& status) {
  if (status == "holds") return "pass";
  if (status == "fails") return "fail";
  if (status == "not assessed") return "na";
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
  t.header = {"ID", "Check", "Verdict", "Measured quantity", "Value", "Required", "Details"};
  for (const json& c : array(cert, "checks")) {
    const std::string id = str(c, "id");
    const std::string verdict = str(c, "verdict");
    const std::string reason = at(c, "reason").is_string() ? at(c, "reason").get<std::string>() : "";
    const std::string shown = reason.empty() ? verdict : verdict + " (" + reason + ")";
    const json& d = at(c, "details");
    const bool has_details = (d.is_object() || d.is_array()) ? !d.empty() : !d.is_null();
    const bool has_bound = at(c, "bound").is_string() && at(c, "tolerance").is_number();
    const std::string bound = has_bound ? at(c, "bound").get<std::string>() + " " : "";
    t.rows.push_back({html::Cell::raw("<code>" + html::escape(id) + "</code>"), str(c, "title"),
                      html::Cell(shown, verdict_class(verdict)), str(c, "quantity"), html::Cell(str(c, "value"), "num"),
                      html::Cell(bound + str(c, "tolerance"), "num"),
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
    const std::string word = str(iv, "status");
    const std::string cls = interval_class(word);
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
      {"camera_frames", "camera frames delivered (camera.rate)"},
      {"camera_frame_restarts", "restarts at frames that changed the measurement"},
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
  int yes = 0, no = 0, partly = 0, na = 0, unassessed = 0;
  for (const json& c : array(cert, "claims")) {
    const std::string h = str(c, "holds");
    yes += h == "yes";
    no += h == "no";
    partly += h == "partly";
    na += h == "not applicable";
    unassessed += h == "not assessed";
  }
  const auto phrase = [](int n, const char* one, const char* many) {
    return std::to_string(n) + " " + (n == 1 ? one : many);
  };
  out += "<p>Of the paper's claims checked on this trajectory: " + phrase(yes, "holds", "hold") + ", " +
         phrase(partly, "holds partly", "hold partly") + ", " + phrase(no, "does not hold", "do not hold") + ", " +
         phrase(na, "is not applicable", "are not applicable") +
         (unassessed ? ", " + phrase(unassessed, "is not assessed", "are not assessed") : std::string()) + ".</p>\n";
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
          "tolerance of the identity check, or is not assessed (νᵀKν below the floor: round-off); the dominant term "
          "is the residual r<sub>*</sub> of largest magnitude where it fails.</p>\n";
  body += intervals_table(certificate) + "</section>\n";

  body += "<section id=\"figures\">\n<h2>4. Figures</h2>\n";
  for (const CertificateFigure& d : certificate_figures(certificate, series))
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
          " document; figures drawn by gnuplot. " + html::kSelfContainedNote + "</footer>\n";

  const std::string page = html::page("vff certificate: " + str(certificate, "name"), body);
  write_text((fs::path(out_dir) / "report.html").string(), page);
}

}  // namespace vff::reports
