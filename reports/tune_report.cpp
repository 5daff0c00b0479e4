#include "tune_report.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "document_access.hpp"
#include "figure.hpp"
#include "html.hpp"
#include "output.hpp"

namespace vff::reports {

namespace {
using json = nlohmann::json;

// The document may lack any member (an older tune.json, a failed run): const operator[] on a
// missing key is undefined behaviour (an assertion in Debug, which ASan's run caught), so
// every read goes through these.
const json& key(const json& j, const char* k) { return doc::at(j, k); }
const json& elem(const json& j, std::size_t i) {
  static const json null_value;
  return j.is_array() && i < j.size() ? j[i] : null_value;
}

std::vector<double> col(const json& s, const char* key) {
  std::vector<double> v;
  if (s.contains(key) && s[key].is_array())
    for (const auto& x : s[key]) v.push_back(x.is_number() ? x.get<double>() : std::nan(""));
  return v;
}

std::string num(const json& j) {
  if (!j.is_number()) return "—";
  std::ostringstream s;
  s.precision(6);
  s << j.get<double>();
  return s.str();
}

Figure overlay(const std::string& title, const std::string& ylabel, const json& b, const json& a, const char* key,
               bool log) {
  Figure f;
  f.title = title;
  f.x.label = "t [s]";
  f.y.label = ylabel;
  f.y.log = log;
  f.series.push_back(make_series("before", col(b, "t"), col(b, key)));
  f.series.push_back(make_series("after (tuned)", col(a, "t"), col(a, key), Style::dashed));
  return f;
}
}  // namespace

void write_tune_report(const std::string& out_dir, const json& doc, const json& before, const json& after) {
  std::string body;
  const json ip = doc.value("ipopt", json::object());
  body += "<h1>vff tune: " + html::escape(doc.value("scenario", json::object()).value("name", std::string("?"))) +
          "</h1>\n";
  body += "<p>Ipopt: <b>" + html::escape(ip.value("name", std::string("?"))) + "</b> — " +
          html::escape(ip.value("meaning", std::string())) + ", after " + num(doc.value("iterations", json())) +
          " iterations; objective " + num(key(key(doc, "before"), "objective")) + " → " +
          num(key(key(doc, "after"), "objective")) + ".</p>\n";

  html::Table gains;
  gains.header = {"gain", "before", "after"};
  const json names = doc.value("free_gains", json::array());
  for (size_t i = 0; i < names.size(); ++i)
    gains.rows.push_back({names[i].is_string() ? names[i].get<std::string>() : std::string("?"),
                          num(elem(key(doc, "gains_before"), i)), num(elem(key(doc, "gains_after"), i))});
  gains.caption = "Free gains (the others are frozen)";
  body += html::table(gains);

  html::Table cons;
  cons.header = {"quantity", "before", "after"};
  auto arr = [](const json& j) {
    std::string s;
    if (j.is_array())
      for (const auto& v : j) s += (s.empty() ? "" : ", ") + num(v);
    return s.empty() ? std::string("—") : s;
  };
  cons.rows.push_back({"constraints (≤ 0 is met)", arr(key(key(doc, "before"), "constraints")), arr(key(key(doc, "after"), "constraints"))});
  cons.rows.push_back({"peak |τ_i| on the output grid [N m]", arr(key(key(doc, "before"), "peak_tau_Nm")),
                       arr(key(key(doc, "after"), "peak_tau_Nm"))});
  cons.rows.push_back({"peak |τ_i| / its bound (tuning.tau_max, or each joint's effort)",
                       arr(key(key(doc, "before"), "peak_tau_ratio")), arr(key(key(doc, "after"), "peak_tau_ratio"))});
  cons.rows.push_back({"peak f_n overshoot (relative)", arr(key(key(doc, "before"), "peak_f_n_overshoot")),
                       arr(key(key(doc, "after"), "peak_f_n_overshoot"))});
  const json lv = doc.value("level", json());
  if (lv.is_object()) {
    const json gb = lv.value("global_before", json()), ga = lv.value("global_after", json());
    const std::string before = num(lv.value("c_star_before", json())) + " (" +
                               (gb.is_object() ? gb.value("binding", std::string()) : std::string("—")) + ")";
    const std::string binding = ga.is_object() ? ga.value("binding", std::string()) : std::string("—");
    const std::string after =
        num(lv.value("c_star_after", json())) +
        (lv.value("c_star_after_source", std::string()) == "followed branch"
             ? " (followed branch; global search " + (ga.is_object() ? num(ga.value("c_effective", json())) : "—") +
                   ", " + binding + ")"
             : " (global search, " + binding + ")");
    cons.rows.push_back({"certified estimator level c* (lowest verified violation), c_req " + num(lv.value("c_req", json())),
                         before, after});
    cons.rows.push_back({"levels of the followed D<=0 branches", arr(lv.value("branches_before", json())),
                         arr(lv.value("branches_after", json()))});
  }
  body += html::table(cons);
  if (lv.is_object() && !lv.value("met", true))
    body += "<p><b>c* at the returned gains is below c_req</b> (" +
            html::escape(lv.value("c_star_after_source", std::string())) + ").</p>\n";

  const json gc = doc.value("gradient_check", json::object());
  const json at = gc.value("at_tuning_tolerances", json::object());
  const std::string not_done = gc.value("not_done", std::string());
  body += "<p>Gradient check at the starting gains, both ways at tight integration tolerances: " +
          (not_done.empty() ? "max relative error of the sensitivity gradient against central differences " +
                                  num(gc.value("max_relative_error", json()))
                            : "not done, " + html::escape(not_done)) +
          ".</p>\n<p>One gradient at the tuning tolerances: " + num(at.value("sensitivity_gradient_time_s", json())) +
          " s by sensitivities (relative error " + num(at.value("sensitivity_gradient_error", json())) + "), " +
          num(at.value("central_difference_time_s", json())) + " s by central differences (relative error " +
          num(at.value("central_difference_error", json())) + "); cost ratio " +
          num(at.value("cost_ratio_fd_over_sens", json())) + ".</p>\n";
  if (doc.value("best_evaluation", 0L) > 0)
    body += "<p>The tuned gains are those of the best feasible point evaluated (evaluation " +
            std::to_string(doc.value("best_evaluation", 0L)) + "), not Ipopt's last iterate.</p>\n";

  const json certs = doc.value("certificates", json::object());
  if (key(certs, "checks").is_array()) {
    html::Table ct;
    ct.header = {"check", "original", "tuned"};
    for (const auto& c : key(certs, "checks"))
      ct.rows.push_back({c.value("title", std::string()), c.value("before", std::string()), c.value("after", std::string())});
    ct.caption = "vff certify on the original and on tuned.yaml";
    body += html::table(ct);
  }

  std::vector<std::pair<std::string, Figure>> figs;
  figs.emplace_back("ec", overlay("Pose error |e_c|", "|e_c|", before, after, "e_c", true));
  figs.emplace_back("ee", overlay("Estimation error |e_e|", "|e_e|", before, after, "e_e", true));
  figs.emplace_back("fn", overlay("Contact force f_n", "f_n [N]", before, after, "f_n", false));
  Figure h;
  h.title = "Objective per Ipopt iteration (outside the restoration phase)";
  h.x.label = "iteration";
  h.y.label = "objective";
  h.y.log = true;
  std::vector<double> it, obj;
  for (const auto& r : doc.value("history", json::array())) {
    if (r.value("restoration", false)) continue;  // the restoration problem's objective, not this one
    it.push_back(r.value("iter", 0));
    obj.push_back(r.value("objective", 0.0));
  }
  h.series.push_back(make_series("objective", it, obj, Style::points));
  figs.emplace_back("history", h);
  for (const auto& [id, f] : figs) body += html::figure(id, render_svg(f, out_dir), html::escape(f.title));

  write_text(out_dir + "/tune.html", html::page("vff tune", body));
}

}  // namespace vff::reports
