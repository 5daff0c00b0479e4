// The figures of report.html from the certificate and series documents.
#include "certificate_figures.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "document_access.hpp"

namespace vff::reports {

namespace {

using namespace doc;

constexpr int kThetaZ = 5;  // e_c/e_e components: px, py, pz, wx, wy, wz
constexpr const char* kContactBand = "#d6d6d6";
constexpr const char* kFailBand = "#f3b4ae";
constexpr const char* kReference = "#7a7a7a";

struct TimeContext {
  std::vector<double> t;
  std::vector<VerticalMarker> impacts;
  std::vector<ShadedInterval> contact;
  std::vector<ShadedInterval> identity_fails;
  bool planar = true;  ///< the paper's planar arm (or a document without the scenario): x, y, θ_z only
};

TimeContext time_context(const json& cert, const json& series) {
  TimeContext c;
  const std::string kind = str(at(at(cert, "scenario"), "robot"), "kind");
  c.planar = kind != "chain" && kind != "urdf";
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

/// e_c or e_e as the paper's Figs. 5 and 6 show them (x, y translation and z rotation) for the
/// planar arm; all six components for a spatial one.
Figure error_figure(const TimeContext& c, const json& series, const char* key, const std::string& title,
                    const std::string& sub) {
  const std::size_t n = c.t.size();
  Figure f = time_figure(c, title, std::string(key) + "   (p [m], e_R [1])", false, true);
  const char* axis[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i)
    if (!c.planar || i < 2)
      f.series.push_back(make_series("p_{" + sub + "," + axis[i] + "} [m]", c.t, component(series, key, i, n)));
  for (int i = 0; i < 3; ++i)
    if (!c.planar || 3 + i == kThetaZ)
      f.series.push_back(make_series("e_{R," + std::string(axis[i]) + "}(R_{" + sub + "}) [1]", c.t,
                                     component(series, key, 3 + i, n)));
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

/// A horizontal reference line at y across the run (a limit), dashed grey.
Series reference_line(const std::string& name, const std::vector<double>& t, double y) {
  Series r = make_series(name, t, std::vector<double>(t.size(), y), Style::dashed);
  r.color = kReference;
  r.width = 1.0;
  return r;
}

/// Joint j's limit `key` (lower, upper, velocity, effort) from the series' joint_limits; NaN
/// where the joint has none.
double joint_limit(const json& series, std::size_t j, const char* key) {
  const json& lim = array(series, "joint_limits");
  return j < lim.size() ? number(at(lim[j], key)) : kNaN;
}

/// One series per joint into f: joint j's component of the vector column `key`, each value x
/// mapped by map(x, j); a joint for which has(j) is false (it lacks the limit) is not drawn.
/// Returns the caption's note naming those joints ("" if none), `what` the missing limit.
template <class Has, class Map>
std::string per_joint_series(Figure& f, const TimeContext& c, const json& series, const char* key, const char* symbol,
                             const char* what, Has has, Map map) {
  const std::size_t n = c.t.size(), nj = array(series, "joint_limits").size();
  std::string none;
  for (std::size_t j = 0; j < nj; ++j) {
    const std::string joint = std::to_string(j + 1);
    // append, not " " + …: GCC 12 flags the temporary's concatenation (-Wrestrict, a false positive)
    if (!has(j)) {
      none.append(" ").append(joint);
      continue;
    }
    std::vector<double> v = component(series, key, j, n);
    for (double& x : v) x = map(x, j);
    f.series.push_back(make_series(std::string(symbol).append("_").append(joint), c.t, std::move(v)));
  }
  f.legend = Legend::outside_right;
  return none.empty() ? none : std::string(" Joints without ").append(what).append(" limit (not drawn):").append(none).append(".");
}

/// The joint figures (kJointFigureCount) of an arm with limits: τ_i / effort_i, the margin to
/// the nearer position limit, |q̇_i| / velocity limit_i. A joint without that limit is left
/// out of the figure and named in its caption.
void joint_figures(const TimeContext& c, const json& series, std::vector<CertificateFigure>& out) {
  const bool saturating = at(series, "saturate_torque").is_boolean() && at(series, "saturate_torque").get<bool>();
  auto limit = [&](const char* key) { return [&series, key](std::size_t j) { return joint_limit(series, j, key); }; };
  const auto effort = limit("effort"), lower = limit("lower"), upper = limit("upper"), velocity = limit("velocity");

  Figure torque = time_figure(c, "Joint torques against their effort limits", "τ_i / effort_i [1]", false, true);
  const std::string no_effort = per_joint_series(
      torque, c, series, "tau", "τ", "an effort", [&](std::size_t j) { return effort(j) > 0; },
      [&](double x, std::size_t j) { return x / effort(j); });
  torque.series.push_back(reference_line("±effort", c.t, 1.0));
  torque.series.push_back(reference_line("", c.t, -1.0));
  out.push_back({"fig-torques", std::move(torque),
                 std::string("<b>Joint torques</b> of the law (18), each divided by its joint's effort limit (the "
                             "URDF's <code>&lt;limit effort&gt;</code>): beyond the dashed lines at ±1 the drives ") +
                     (saturating ? "saturate (robot.torque_limits: saturate): the plant receives ±effort there, and "
                                   "the budget carries the difference as r<sub>sat</sub>."
                                 : "of a real arm would saturate; here (robot.torque_limits: report) the plant "
                                   "receives the law's torque whatever its size.") +
                     no_effort});

  Figure margin = time_figure(c, "Joint position margins", "distance to the nearer limit [rad]", false, true);
  const std::string no_range = per_joint_series(
      margin, c, series, "q", "q", "a position", [&](std::size_t j) { return !std::isnan(lower(j)) || !std::isnan(upper(j)); },
      [&](double x, std::size_t j) {
        const double lo = lower(j), hi = upper(j);
        return std::isnan(lo) ? hi - x : std::isnan(hi) ? x - lo : std::min(x - lo, hi - x);
      });
  margin.series.push_back(reference_line("limit", c.t, 0.0));
  out.push_back({"fig-joint-margins", std::move(margin),
                 "<b>Joint position margins</b>: each joint's distance to the nearer of its position limits [rad]; "
                 "below the dashed line at 0 the joint is outside its range (a joint_position_limit event)." +
                     no_range});

  Figure speed = time_figure(c, "Joint speeds against their velocity limits", "|q̇_i| / velocity limit_i [1]", false, true);
  const std::string no_velocity = per_joint_series(
      speed, c, series, "qd", "q̇", "a velocity", [&](std::size_t j) { return velocity(j) > 0; },
      [&](double x, std::size_t j) { return std::fabs(x) / velocity(j); });
  speed.series.push_back(reference_line("velocity limit", c.t, 1.0));
  out.push_back({"fig-joint-speeds", std::move(speed),
                 "<b>Joint speeds</b> |q̇<sub>i</sub>| divided by each joint's velocity limit; above the dashed line "
                 "at 1 a real arm's drive could not follow (a joint_velocity_limit event)." +
                     no_velocity});
}

}  // namespace

std::vector<CertificateFigure> certificate_figures(const json& cert, const json& series) {
  const TimeContext c = time_context(cert, series);
  const std::size_t n = c.t.size();
  std::vector<CertificateFigure> out;

  out.push_back({"fig-e-c", error_figure(c, series, "e_c", "Control error e_c (paper Fig. 5)", "ec"),
                 std::string("<b>Control error e<sub>c</sub></b> (the paper's Fig. 5): ") +
                     (c.planar ? "translation x, y [m] and the z component "
                               : "the translation x, y, z [m] and the three components ") +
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
  for (const char* key : {"r_est", "r_feas", "r_free", "r_w", "r_model", "r_sat", "r_meas"}) {
    const std::string k = key;
    budget.series.push_back(make_series("|r_{" + k.substr(2) + "}|", c.t, absolute(column(series, key, n))));
  }
  Series scale = make_series("ν^TKν (scale)", c.t, nuknu, Style::dashed);
  scale.color = kReference;
  budget.series.push_back(std::move(scale));
  budget.legend = Legend::outside_right;
  out.push_back({"fig-budget", std::move(budget),
                 "<b>Residual budget</b> V̇ = −νᵀKν + r<sub>est</sub> + r<sub>feas</sub> + r<sub>free</sub> + "
                 "r<sub>w</sub> + r<sub>model</sub> + r<sub>sat</sub> (MODEL.md §8): magnitude of each term, log axis, with νᵀKν for "
                 "scale. Grey: contact phases; dashed vertical lines: impacts. A term that is zero throughout "
                 "cannot be drawn on a log axis and is named under the plot."});

  out.push_back({"fig-features", features_figure(series),
                 "<b>Image plane.</b> True features (filled) and the paths of the estimated features "
                 "f(ḡ<sub>co</sub>) (lines, open circles at the first sample), in image coordinates "
                 "(focal length units), equal scales on both axes."});
  if (!array(series, "joint_limits").empty()) joint_figures(c, series, out);
  return out;
}

}  // namespace vff::reports
