#include "roa_report.hpp"
#include "samples_file.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

#include "figure.hpp"
#include "html.hpp"
#include "output.hpp"
#include "roa/label.hpp"
#include "roa_json.hpp"

namespace vff::reports {

using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const json& at(const json& j, const char* key) {
  static const json null;
  return j.is_object() && j.contains(key) ? j[key] : null;
}
double number(const json& j) { return j.is_number() ? j.get<double>() : kNaN; }
std::string fmt(double v, const char* f = "%.4g") {
  if (!std::isfinite(v)) return std::isnan(v) ? "—" : (v > 0 ? "∞" : "−∞");
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
std::string text(const json& j) {
  if (j.is_string()) return j.get<std::string>();
  if (j.is_number()) return fmt(j.get<double>());
  if (j.is_boolean()) return j.get<bool>() ? "yes" : "no";
  if (j.is_null()) return "—";
  return j.dump();
}

std::string label_color(const std::string& l) {
  using roa::SampleLabel;
  if (roa::has_label(l, SampleLabel::converged)) return "#1b9e77";
  if (roa::has_label(l, SampleLabel::converged_outside_domain)) return "#7570b3";
  if (roa::has_label(l, SampleLabel::not_converged)) return "#d95f02";
  if (l == roa::failed_label(EventKind::kinematic_singularity)) return "#e7298a";
  if (l == roa::failed_label(EventKind::feature_behind_camera)) return "#e6ab02";
  if (l == roa::failed_label(roa::SampleFailure::ik_unreachable)) return "#a6761d";
  return "#666666";
}

std::string axis_label(const std::string& name) {
  std::string unit;
  if (name.rfind("theta", 0) == 0 || name == "p_ee_angle") unit = " [rad]";
  else if (name.rfind("p_", 0) == 0) unit = " [m]";
  return gnuplot_literal(name + "(0)" + unit);
}

/// Rings of a region (json "rings" of cells or alpha_shape) as one line series, NaN between rings.
Series rings_series(const json& rings, const std::string& name, Style style, const std::string& color) {
  Series s = make_series(name, {}, {}, style);
  s.color = color;
  s.width = 2.0;
  if (!rings.is_array()) return s;
  for (const json& r : rings) {
    const json& v = at(r, "vertices");
    if (!v.is_array() || v.empty()) continue;
    for (const json& p : v) {
      s.x.push_back(number(p[0]));
      s.y.push_back(number(p[1]));
    }
    s.x.push_back(number(v[0][0]));
    s.y.push_back(number(v[0][1]));
    s.x.push_back(kNaN);
    s.y.push_back(kNaN);
  }
  return s;
}

const json& cell_rings(const json& doc, const char* region) { return at(at(at(at(doc, "regions"), region), "cells"), "rings"); }

std::string variant_name(const json& doc) {
  const std::string v = text(at(doc, "variant"));
  return v == "—" || v.empty() ? "as given" : v;
}

/// What the caption adds when the proven set is too small to show on the map.
std::string proven_note(const json& doc) {
  const json& proven = at(at(doc, "regions"), "proven");
  if (!proven.is_object() || number(at(proven, "inside")) > 0) return "";
  return " (here c_lo = " + fmt(number(at(at(at(doc, "estimator"), "proven"), "c_lo"))) + " and the proven set covers none of the " +
         std::to_string(std::llround(number(at(proven, "total")))) + " points of that grid: too small to draw)";
}

/// `hex` ("#rrggbb") mixed with white: a cell's fill, light enough for the outlines on it.
std::string tint(const std::string& hex, double white) {
  if (hex.size() != 7 || hex[0] != '#') return hex;
  char out[8];
  unsigned rgb[3];
  for (int k = 0; k < 3; ++k) {
    const unsigned v = static_cast<unsigned>(std::stoul(hex.substr(1 + 2 * k, 2), nullptr, 16));
    rgb[k] = static_cast<unsigned>(std::lround(v + (255 - v) * white));
  }
  std::snprintf(out, sizeof out, "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
  return out;
}

/// The slice map of one sweep: its samples by label — filled grid cells (a sample's cell
/// is the grid spacing around it), or dots — with the count of each label in the legend,
/// the converged region's boundary, the sampled level set E = c*, the proven set E < c_lo
/// (when the sweep proved one) and (for the main sweep) the converged boundaries of the variants.
Figure slice_map(const json& doc, const std::vector<json>& others, bool dots) {
  Figure f;
  const json& axes = at(doc, "axes");
  const json& map = at(doc, "map");
  const std::string xa = text(at(axes[0], "name")), ya = text(at(axes[1], "name"));
  f.title = gnuplot_literal("loop (B), " + variant_name(doc));
  f.x.label = axis_label(xa);
  f.y.label = axis_label(ya);
  const auto spacing = [&](const json& a) {
    const int n = at(a, "count").is_number() ? at(a, "count").get<int>() : 2;
    return (number(at(a, "max")) - number(at(a, "min"))) / std::max(n - 1, 1);
  };
  const double dx = spacing(axes[0]), dy = spacing(axes[1]);
  const double mx = dots ? 0 : dx / 2, my = dots ? 0 : dy / 2;  // cells reach half a cell past the axis ends
  f.x.min = number(at(axes[0], "min")) - mx;
  f.x.max = number(at(axes[0], "max")) + mx;
  f.y.min = number(at(axes[1], "min")) - my;
  f.y.max = number(at(axes[1], "max")) + my;
  f.legend = Legend::outside_right;
  f.width = 1000;
  f.height = 600;
  // A third axis: show the slice at its middle value.
  std::string za;
  double z_mid = kNaN;
  if (axes.size() == 3) {
    za = text(at(axes[2], "name"));
    const double lo = number(at(axes[2], "min")), hi = number(at(axes[2], "max"));
    const int n = at(axes[2], "count").get<int>();
    z_mid = lo + (hi - lo) * ((n - 1) / 2) / (n - 1);
    f.title += gnuplot_literal(", " + za + " = " + fmt(z_mid));
  }
  std::map<std::string, Series> by_label;
  const json& labels = at(map, "label");
  for (size_t i = 0; labels.is_array() && i < labels.size(); ++i) {
    if (!za.empty() && std::abs(number(map[za][i]) - z_mid) > 1e-12 * (1 + std::abs(z_mid))) continue;
    const std::string l = labels[i].get<std::string>();
    auto it = by_label.find(l);
    if (it == by_label.end()) {
      Series s = make_series("", {}, {}, dots ? Style::points : Style::cells);
      s.color = dots ? label_color(l) : tint(label_color(l), 0.45);
      s.width = at(axes[0], "count").get<int>() > 20 ? 0.9 : 1.5;
      s.cell_w = dx;
      s.cell_h = dy;
      it = by_label.emplace(l, s).first;
    }
    it->second.x.push_back(number(map[xa][i]));
    it->second.y.push_back(number(map[ya][i]));
  }
  for (auto& [l, s] : by_label) {
    s.name = gnuplot_literal(l + " (" + std::to_string(s.x.size()) + ")");
    f.series.push_back(s);
  }
  if (axes.size() == 2) {
    f.series.push_back(rings_series(cell_rings(doc, "converged"), gnuplot_literal("converged region (cells)"),
                                    Style::line, "#000000"));
    const std::string c = fmt(number(at(doc, "c_star")));
    f.series.push_back(rings_series(cell_rings(doc, "certified"), gnuplot_literal("sampled level: E(g_ee(0)) = c* = " + c),
                                    Style::dashed, "#1f78b4"));
    const json& proven = at(at(doc, "regions"), "proven");
    if (proven.is_object() && number(at(proven, "inside")) > 0) {
      const std::string lo = fmt(number(at(at(at(doc, "estimator"), "proven"), "c_lo")));
      Series p = rings_series(at(at(proven, "cells"), "rings"),
                              gnuplot_literal("proven: E(g_ee(0)) < c_lo = " + lo), Style::line, "#6a3d9a");
      p.width = 3.0;
      f.series.push_back(p);
    }
    for (const json& o : others)
      f.series.push_back(rings_series(cell_rings(o, "converged"),
                                      gnuplot_literal("converged, " + variant_name(o)), Style::dashed, "#b15928"));
  }
  return f;
}

std::string region_row_value(const json& doc, const char* region, const char* method) {
  const json& r = at(at(doc, "regions"), region);
  const int dims = at(r, "dims").is_number() ? at(r, "dims").get<int>() : 0;
  if (dims == 2) return fmt(number(at(at(r, method), "area")));
  if (dims == 3) return fmt(number(at(r, std::string(method) == "cells" ? "cells_volume" : "alpha_shape_volume")));
  return fmt(number(at(r, "measure")));
}

std::string labels_table(const json& doc, const std::vector<json>& variants) {
  html::Table t;
  t.header = {"label", variant_name(doc)};
  for (const json& v : variants) t.header.push_back(variant_name(v));
  std::set<std::string> all;
  for (const auto& [k, v] : at(doc, "labels").items()) all.insert(k);
  for (const json& d : variants)
    for (const auto& [k, v] : at(d, "labels").items()) all.insert(k);
  for (const std::string& l : all) {
    std::vector<html::Cell> row = {html::Cell::raw("<span style=\"color:" + label_color(l) + "\">●</span> " +
                                                   html::escape(l))};
    row.emplace_back(text(at(at(doc, "labels"), l.c_str())));
    for (const json& v : variants) row.emplace_back(text(at(at(v, "labels"), l.c_str())));
    t.rows.push_back(row);
  }
  std::vector<html::Cell> total = {html::Cell("total")};
  total.emplace_back(text(at(doc, "samples")));
  for (const json& v : variants) total.emplace_back(text(at(v, "samples")));
  t.rows.push_back(total);
  t.caption = "Labels of MODEL.md §9: converged (in contact, errors and λ − λ_d below the tolerance at T, |ê_R| ≤ 1 "
              "throughout), converged_outside_domain (converged, but the (11) domain was left), not_converged, "
              "failed:<reason> (a failure event ended the run).";
  return html::table(t);
}

std::string regions_table(const json& doc, const std::vector<json>& variants) {
  const int dims = at(doc, "axes").size();
  const std::string unit = dims == 3 ? "volume" : dims == 2 ? "area" : "length";
  html::Table t;
  t.header = {"region (" + unit + " in axis units)", "method", variant_name(doc)};
  for (const json& v : variants) t.header.push_back(variant_name(v));
  const char* regions[][2] = {{"converged", "converged"},
                              {"converged_any", "converged or converged_outside_domain"},
                              {"estimator_converged", "estimator alone converges (|ê_R| ≤ 1, E non-increasing)"},
                              {"certified_samples", "sampled level set: E(g_ee(0)) < c*, sweep cells"},
                              {"certified", "sampled level set: E(g_ee(0)) < c*, 4× finer grid"}};
  for (const auto& r : regions)
    for (const char* method : {"cells", "alpha_shape"}) {
      if (std::string(method) == "alpha_shape" && std::string(r[0]).rfind("certified", 0) == 0) continue;
      std::vector<html::Cell> row = {html::Cell(r[1]), html::Cell(method)};
      row.emplace_back(region_row_value(doc, r[0], method));
      for (const json& v : variants) row.emplace_back(region_row_value(v, r[0], method));
      t.rows.push_back(row);
    }
  t.caption = "Cells: every sample owns the box of half a spacing around it (boundary halfway between inside and "
              "outside samples). Alpha shape (CGAL): the region spanned by the inside samples (lies inside the true "
              "region by up to one spacing).";
  return html::table(t);
}

std::string estimator_section(const json& doc) {
  const json& e = at(doc, "estimator");
  std::string s = "<p>Level of the sampled set (an upper bound on the true c*, not a proof): <b>c* = " + html::escape(fmt(number(at(doc, "c_star")), "%.6g")) +
                  "</b> (" + html::escape(text(at(doc, "c_source"))) + "); the analytic level of (11) is 1 " +
                  "(E(g_ee) &lt; 1 ⇒ |θ_ee| &lt; π/2), so the effective level is min(c*, 1) = " +
                  html::escape(fmt(std::min(number(at(doc, "c_star")), 1.0), "%.6g")) + ".</p>\n";
  if (!e.is_object()) return s + "<p>c* was given on the command line, not estimated.</p>\n";
  html::Table t;
  t.header = {"quantity", "value"};
  auto row = [&](const char* k, const std::string& v) { t.rows.push_back({html::Cell(k), html::Cell(v)}); };
  row("binding condition", text(at(e, "binding")));
  const json& gm = at(e, "minimiser");
  auto vec3 = [](const json& v) {
    if (!v.is_array() || v.size() != 3) return std::string("—");
    return "(" + fmt(number(v[0])) + ", " + fmt(number(v[1])) + ", " + fmt(number(v[2])) + ")";
  };
  row("minimiser g_ee: p [m]", vec3(at(gm, "p")));
  row("minimiser g_ee: rotation vector [rad]", vec3(at(gm, "rotation_vector")));
  row("minimiser: D, |ê_R|", text(at(at(gm, "point"), "D")) + ", " + text(at(at(gm, "point"), "eR_norm")));
  row("c* is", text(at(e, "c_star_is")));
  row("design samples", text(at(e, "samples")));
  row("Ipopt solves", text(at(at(e, "ipopt"), "solves")));
  row("wall time [s]", text(at(e, "wall_time_s")));
  s += html::table(t);
  const json& pc = at(e, "per_condition");
  if (pc.is_array()) {
    html::Table c;
    c.header = {"condition", "smallest violating E", "found by", "violating points"};
    for (const json& p : pc)
      c.rows.push_back({html::Cell(text(at(p, "condition"))), html::Cell(text(at(p, "E_min"))),
                        html::Cell(text(at(p, "source"))), html::Cell(text(at(p, "violating_points")))});
    s += html::table(c);
  }
  s += "<p class=\"note\">" + html::escape(text(at(e, "statement"))) + "</p>\n";
  const json& pr = at(e, "proven");
  if (pr.is_object())
    s += "<p class=\"verdict-line\"><span class=\"badge pass\">PROVEN</span> c* ≥ c_lo = " +
         html::escape(fmt(number(at(pr, "c_lo")), "%.6g")) + " (" + html::escape(text(at(pr, "method"))) + "; " +
         html::escape(text(at(pr, "boxes"))) + " boxes, depth " + html::escape(text(at(pr, "depth"))) + ", " +
         html::escape(text(at(pr, "wall_time_s"))) + " s); the ratio to the sampled upper bound is " +
         html::escape(fmt(number(at(pr, "gap_ratio")), "%.3g")) + ".</p>\n";
  else
    s += "<p>No level is proven here (the sweep ran with <code>--prove-boxes 0</code> or <code>--c-star</code>); every "
         "level on this page is the sampled upper bound.</p>\n";
  return s;
}

std::string soundness_section(const json& doc) {
  const json& s = at(doc, "soundness");
  const bool sound = at(s, "sound").is_boolean() && at(s, "sound").get<bool>();
  std::string out = "<p class=\"verdict-line\">" + std::string(sound ? "<span class=\"badge pass\">SAMPLED CHECK PASSED</span> "
                                                                     : "<span class=\"badge fail\">VIOLATED</span> ") +
                    html::escape(text(at(s, "verdict"))) + "</p>\n";
  out += "<p>Samples inside the sampled level set: " + html::escape(text(at(s, "inside"))) + "; their loop-(B) runs reached the horizon in " +
         html::escape(text(at(s, "reached_horizon"))) + " cases and ended in an arm failure in " +
         html::escape(text(at(s, "arm_failures"))) +
         " (an arm failure is not a violation: the estimator's level does not speak of the arm).</p>\n";
  const json& il = at(s, "inside_labels");
  if (il.is_object() && !il.empty()) {
    html::Table t;
    t.header = {"label of loop (B) inside the sampled level set", "samples"};
    for (const auto& [k, v] : il.items()) t.rows.push_back({html::Cell(k), html::Cell(text(v))});
    t.caption = "Where the estimator's sampled level holds and the arm still fails, the failure is the arm's (label), "
                "not the estimator's.";
    out += html::table(t);
  }
  const json& v = at(s, "violations");
  if (v.is_array() && !v.empty()) {
    html::Table t;
    t.header = {"sample", "at", "what"};
    for (size_t i = 0; i < v.size() && i < 50; ++i)
      t.rows.push_back({html::Cell(text(at(v[i], "index"))), html::Cell(at(v[i], "at").dump()),
                        html::Cell(text(at(v[i], "what")))});
    t.caption = v.size() > 50 ? "First 50 of " + std::to_string(v.size()) + " violations (all in roa.json)." : "";
    out += html::table(t);
  }
  return out;
}

std::string comparison_section(const json& doc) {
  const json& c = at(doc, "comparison");
  if (!c.is_array() || c.empty()) return "";
  html::Table t;
  t.header = {"variant", "converged: both", "as given only", "variant only", "area as given", "area variant"};
  for (const json& r : c)
    t.rows.push_back({html::Cell(text(at(r, "variant"))), html::Cell(text(at(r, "both"))),
                      html::Cell(text(at(r, "main_only"))), html::Cell(text(at(r, "variant_only"))),
                      html::Cell(text(at(r, "main_area"))), html::Cell(text(at(r, "variant_area")))});
  return html::table(t);
}

std::string throughput_section(const json& doc, const std::vector<json>& variants) {
  html::Table t;
  t.header = {"sweep", "threads", "computed", "resumed", "wall [s]", "samples/s", "mean runner time [ms]"};
  auto row = [&](const json& d) {
    const json& tp = at(d, "throughput");
    const double comp = number(at(tp, "computed"));
    t.rows.push_back({html::Cell(variant_name(d)), html::Cell(text(at(tp, "threads"))), html::Cell(text(at(tp, "computed"))),
                      html::Cell(text(at(tp, "resumed"))), html::Cell(text(at(tp, "wall_time_s"))),
                      html::Cell(text(at(tp, "samples_per_s"))),
                      html::Cell(fmt(comp > 0 ? 1e3 * number(at(tp, "runner_time_s")) / comp : kNaN))});
  };
  row(doc);
  for (const json& v : variants) row(v);
  t.caption = "Throughput of the run that wrote the report (a merged or resumed sweep shows only what it computed).";
  return html::table(t);
}

}  // namespace

std::string roa_brief(const json& doc) {
  std::string s;
  auto one = [&](const json& d) {
    s += "[" + variant_name(d) + "] labels:";
    for (const auto& [k, v] : at(d, "labels").items()) s += " " + k + " " + text(v);
    s += "\n  converged region " + fmt(number(at(at(at(d, "regions"), "converged"), "measure"))) +
         ", estimator region " + fmt(number(at(at(at(d, "regions"), "estimator_converged"), "measure"))) +
         ", sampled level set " + fmt(number(at(at(d, "conservativeness"), "certified_measure"))) + " (c* = " +
         fmt(number(at(d, "c_star")), "%.6g") + ", " + text(at(d, "c_source")) + "), conservativeness ratio " +
         fmt(number(at(at(d, "conservativeness"), "ratio"))) + "\n  soundness: " +
         text(at(at(d, "soundness"), "verdict")) + "\n";
    const json& tp = at(d, "throughput");
    if (tp.is_object())
      s += "  " + text(at(tp, "computed")) + " samples in " + text(at(tp, "wall_time_s")) + " s on " +
           text(at(tp, "threads")) + " threads: " + text(at(tp, "samples_per_s")) + " samples/s\n";
  };
  one(doc);
  if (at(doc, "variants").is_array())
    for (const json& v : at(doc, "variants")) one(v);
  return s;
}

void write_roa_report(const std::string& out_dir, const json& doc, bool dots) {
  ensure_directory(out_dir);
  std::vector<json> variants;
  if (at(doc, "variants").is_array())
    for (const json& v : at(doc, "variants")) variants.push_back(v);

  std::string axes_text;
  for (const json& a : at(doc, "axes"))
    axes_text += (axes_text.empty() ? "" : " × ") + text(at(a, "name")) + " ∈ [" + fmt(number(at(a, "min"))) + ", " +
                 fmt(number(at(a, "max"))) + "] (" + text(at(a, "count")) + ")";
  std::string body = "<header>\n<h1>Region of attraction: " + html::escape(text(at(doc, "scenario"))) + "</h1>\n";
  body += "<p class=\"meta\"><span>loop (B)</span><span>" + html::escape(axes_text) + "</span><span>horizon " +
          html::escape(text(at(doc, "horizon_s"))) + " s</span><span>tolerance " +
          html::escape(text(at(doc, "convergence_tol"))) + "</span><span>" + html::escape(text(at(doc, "schema"))) +
          "</span></p>\n";
  const bool sound = at(at(doc, "soundness"), "sound") == true;
  body += "<p class=\"verdict-line\">Estimator certificate: " +
          std::string(sound ? "<span class=\"badge pass\">SAMPLED CHECK PASSED</span>" : "<span class=\"badge fail\">VIOLATED</span>") +
          " &nbsp; c* = " + html::escape(fmt(number(at(doc, "c_star")), "%.6g")) + " &nbsp; conservativeness ratio " +
          html::escape(fmt(number(at(at(doc, "conservativeness"), "ratio")))) + "</p>\n";
  body += "<nav><a href=\"#map\">Slice map</a><a href=\"#labels\">Labels</a><a href=\"#regions\">Regions</a><a "
          "href=\"#estimator\">c*</a><a href=\"#soundness\">Soundness</a><a href=\"#throughput\">Throughput</a></nav>\n"
          "</header>\n";

  body += "<section id=\"map\">\n<h2>1. Slice map</h2>\n";
  body += html::figure("map-main", render_svg(slice_map(doc, variants, dots), out_dir),
                       std::string(dots ? "Samples" : "Grid cells (one per sample)") +
                           " coloured by label, with the count of each; solid: boundary of the converged region (cells); dashed blue: the "
                       "sampled estimator level set E(g_ee(0)) = c* (an upper estimate of the level); thick purple: "
                       "the proven set E(g_ee(0)) < c_lo, where the sweep proved one (drawn on a 4x finer grid)" +
                           proven_note(doc) +
                           std::string(variants.empty() ? "" : "; dashed brown: the converged region of the variant") +
                           ".");
  for (size_t i = 0; i < variants.size(); ++i)
    body += html::figure("map-variant-" + std::to_string(i), render_svg(slice_map(variants[i], {doc}, dots), out_dir),
                         html::escape("The same sweep with " + variant_name(variants[i]) +
                                      "; dashed brown: the converged region as given."));
  body += comparison_section(doc);
  body += "</section>\n";
  body += "<section id=\"labels\">\n<h2>2. Labels</h2>\n" + labels_table(doc, variants) + "</section>\n";
  body += "<section id=\"regions\">\n<h2>3. Regions and conservativeness</h2>\n" + regions_table(doc, variants);
  body += "<p>Conservativeness ratio (sampled level set / estimator-converged measure, both about the estimator only): <b>" +
          html::escape(fmt(number(at(at(doc, "conservativeness"), "ratio")))) + "</b>. " +
          html::escape(text(at(at(doc, "conservativeness"), "meaning"))) + ".</p>\n</section>\n";
  body += "<section id=\"estimator\">\n<h2>4. The estimator level c* (sampled: an upper bound) and how it was found</h2>\n" + estimator_section(doc) +
          "</section>\n";
  body += "<section id=\"soundness\">\n<h2>5. Sampled soundness check</h2>\n" + soundness_section(doc);
  for (const json& v : variants) body += "<h3>" + html::escape(variant_name(v)) + "</h3>\n" + soundness_section(v);
  body += "</section>\n";
  body += "<section id=\"throughput\">\n<h2>6. Throughput</h2>\n" + throughput_section(doc, variants) + "</section>\n";
  body += "<footer>Written by vff from a vff.roa/1 document (roa.json); figures drawn by gnuplot. ";
  body += html::kSelfContainedNote;
  body += "</footer>\n";
  const std::string page = html::page("vff ROA: " + text(at(doc, "scenario")), body);
  write_text((fs::path(out_dir) / "roa.html").string(), page);
}

std::string write_estimator_outputs(const std::string& out_dir, const roa::EstimatorRoa& r,
                                    const proof::ProofResult* proven) {
  ensure_directory(out_dir);
  write_json(out_dir + "/estimator.json", estimator_json(r, proven));
  return r.full() + "\n" + (proven ? proof_line(*proven, std::min(r.c_star, r.c_analytic)) : std::string()) + "wrote " +
         out_dir + "/estimator.json\n";
}

std::string write_region_outputs(const std::string& out_dir, const roa::RegionSweepResult& r, const Formats& formats,
                                 bool dots) {
  const json doc = roa_json(r.main, r.variants, r.comparison);
  write_json(out_dir + "/roa.json", doc);
  write_roa_report(out_dir, doc, dots);
  std::string wrote = roa_brief(doc) + "wrote " + out_dir + "/roa.html, " + out_dir + "/roa.json, " + out_dir + "/samples.csv";
  Formats data = formats;
  data.csv = false;  // samples.csv is the sweep's own journal, always there
  for (const std::string& f : write_data_files(out_dir + "/samples", samples_data(r.main, doc), data)) wrote += ", " + f;
  return wrote + "\n";
}

}  // namespace vff::reports
