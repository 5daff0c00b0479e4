// vff margins SCENARIO --param NAME [--range FROM:TO[:log]] [--param …] [--criterion C]
//             [--checks ID,…] [--tol X] [--scan N] [--bisections B] [--threads N] [--out DIR]
// (docs/MODEL.md §12; analysis/margins; the page is reports/margins_report.)
#include <cstdio>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "margins/margins.hpp"
#include "margins_json.hpp"
#include "scenario/format.hpp"
#include "scenario/scenario.hpp"

namespace vff::cli {

namespace {
struct MarginsArgs {
  ScenarioArgs sc;
  std::vector<std::string> params, ranges;
  std::string criterion = "converged";
  std::string checks;  ///< comma-separated check ids
  margins::MarginOptions o;
  std::string out = "vff-out";
};

std::vector<CheckId> parse_checks(const std::string& list) {
  std::vector<CheckId> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    bool found = false;
    for (CheckId id : kCheckIds)
      if (item == name(id)) {
        out.push_back(id);
        found = true;
      }
    if (!found) {
      std::string all;
      for (CheckId id : kCheckIds) all += (all.empty() ? "" : ", ") + std::string(name(id));
      throw ScenarioError("--checks: unknown check \"" + item + "\" (one of " + all + ")");
    }
  }
  return out;
}

std::string value_text(const std::optional<double>& v) { return v ? sig(*v, 6) : "-"; }

int run_margins(MarginsArgs& a) {
  Study st = load_with_overrides(a.sc);
  if (st.model.sim.loop != LoopKind::B)
    throw ScenarioError(st.model.source + ": simulation.model: vff margins runs loop (B), the scenario asks for (A)");
  if (a.ranges.size() > a.params.size())
    throw ScenarioError("--range: " + std::to_string(a.ranges.size()) + " ranges for " + std::to_string(a.params.size()) +
                        " parameters (the i-th --range is the i-th --param's)");
  const auto crit = margins::parse_criterion(a.criterion);
  if (!crit) throw ScenarioError("--criterion: must be converged, contact or certificate, got " + a.criterion);
  a.o.criterion = *crit;
  if (!a.checks.empty()) {
    if (*crit != margins::Criterion::certificate) throw ScenarioError("--checks: needs --criterion certificate");
    a.o.checks = parse_checks(a.checks);
  }
  std::vector<margins::ParameterRange> ranges;
  for (size_t i = 0; i < a.params.size(); ++i) {
    const margins::ParameterInfo info = margins::parameter_info(st, a.params[i]);
    margins::ParameterRange r = info.range;
    if (i < a.ranges.size()) {
      try {
        r = margins::parse_range(a.params[i], a.ranges[i]);
      } catch (const std::invalid_argument& e) {
        throw ScenarioError(e.what());
      }
    } else if (r.from == r.to) {
      throw ScenarioError("--param " + a.params[i] + ": has no default range: give --range FROM:TO (its value in " +
                          st.model.source + " is " + shortest(info.nominal) + ")");
    }
    for (const auto& other : ranges)
      if (other.name == r.name) throw ScenarioError("--param " + r.name + ": given twice");
    ranges.push_back(r);
  }
  if (const std::string e = a.o.validate(); !e.empty()) throw ScenarioError("vff margins: " + e);
  prepare_out(a.out);
  const margins::MarginsResult res = margins::find_margins(st, ranges, a.o);
  reports::write_margins(a.out, res);

  std::printf("margins of %s, criterion %s", res.scenario.c_str(), margins::name(res.options.criterion));
  if (res.options.criterion == margins::Criterion::converged) std::printf(" (tol %s)", sig(res.tol, 3).c_str());
  std::printf(" — sampled brackets (scan %d, bisections %d), not proofs:\n", a.o.scan, a.o.bisections);
  for (const margins::ParameterMargin& p : res.parameters) {
    std::printf("  %-24s %-18s margin %-12s first failing %-12s", p.info.name.c_str(), margins::name(p.status),
                value_text(p.margin).c_str(), value_text(p.first_failing).c_str());
    if (const margins::Evaluation* f = p.failing())
      std::printf(" %s%s%s", f->label.c_str(), f->growing ? ", excites " : "", f->growing ? name(*f->growing) : "");
    if (!p.passes_again_at.empty()) std::printf(" (non-monotone: passes again beyond)");
    std::printf("\n");
  }
  std::printf("wrote %s/margins.json, %s/margins.html (%d runs, %.2f s, %d threads)\n", a.out.c_str(), a.out.c_str(),
              res.evaluations, res.wall_time_s, res.threads);
  return res.all_start_pass ? kExitOk : kExitCheckFailed;
}
}  // namespace

void register_margins(CLI::App& app, Registry& r) {
  auto a = std::make_shared<MarginsArgs>();
  CLI::App* sub = app.add_subcommand(
      "margins", "robustness margins: how far each parameter may move before the scenario fails a criterion; "
                 "writes margins.json, margins.html");
  add_scenario_options(*sub, a->sc);
  std::string listed;
  for (const auto& n : margins::listed_parameters()) listed += (listed.empty() ? "" : ", ") + n;
  sub->add_option("--param", a->params,
                  "a parameter: a numeric key of the scenario (camera.latency, …) or a derived error; with a default "
                  "range: " + listed)
      ->required();
  sub->add_option("--range", a->ranges, "FROM:TO[:log|linear] of the i-th --param (default: its listed range)");
  sub->add_option("--criterion", a->criterion, "converged, contact or certificate")->capture_default_str();
  sub->add_option("--checks", a->checks, "with --criterion certificate: the checks that must pass, id,… (default all)");
  add_number(*sub, "--tol", a->o.tol, "converged: the error tolerance (default the scenario's certificate.convergence_tol)",
             0, 1e6, true);
  add_number(*sub, "--scan", a->o.scan, "values of the scan, both ends included (default 9)", 2, 1000);
  add_number(*sub, "--bisections", a->o.bisections, "bisection steps after the scan (default 8)", 0, 60);
  add_number(*sub, "--threads", a->o.threads, "threads (0: all cores; the result does not depend on it)", 0, 1024);
  add_number(*sub, "--output-dt", a->o.output_dt, "[s] output grid of each run (default 0.01)", 0, 1e6, true);
  sub->add_option("--out", a->out, "output directory (created)")->capture_default_str();
  r.push_back({sub, [a] { return run_margins(*a); }});
}

}  // namespace vff::cli
