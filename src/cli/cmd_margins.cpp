// vff margins SCENARIO --param NAME [--range FROM:TO[:log]] [--param …] [--criterion C]
//             [--checks ID,…] [--tol X] [--scan N] [--bisections B] [--threads N] [--out DIR]
//             [--progress auto|on|off]
// (docs/MODEL.md §12; analysis/margins; the page is reports/margins_report.)
#include <cstdio>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "margins/margins.hpp"
#include "margins_json.hpp"
#include "roa/cluster.hpp"
#include "scenario/format.hpp"
#include "scenario/scenario.hpp"

namespace vff::cli {

namespace {
struct MarginsArgs {
  ScenarioArgs sc;
  /// (parameter, its --range or ""), in the order of the command line: a --range belongs to the
  /// --param before it.
  std::vector<std::pair<std::string, std::string>> params;
  std::string order_error;  ///< a --range before any --param, or a second one for a --param
  std::string criterion = "converged";
  std::string checks;  ///< comma-separated check ids
  std::vector<std::string> sets;  ///< --set KEY=VALUE: edits of the base scenario
  margins::MarginOptions o;
  std::string out = "vff-out";
  std::string progress = "auto";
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
  if (!a.sets.empty()) {
    nlohmann::json e = st.model.echo;
    std::string given;
    for (const std::string& spec : a.sets) {
      const auto eq = spec.find('=');
      if (eq == std::string::npos || eq == 0)
        throw ScenarioError("--set \"" + spec + "\": expected KEY=VALUE, e.g. camera.pixel_noise=0");
      try {
        apply_override(e, spec.substr(0, eq), spec.substr(eq + 1));
      } catch (const ScenarioError& x) {
        throw ScenarioError("--set \"" + spec + "\": " + x.what());
      }
      given += " " + spec;
    }
    const std::string source = st.model.source;
    st = reload_study(e, source + " with" + given);
    st.model.source = source;
  }
  if (st.model.sim.loop != LoopKind::B)
    throw ScenarioError(st.model.source + ": simulation.model: vff margins runs loop (B), the scenario asks for (A)");
  if (!a.order_error.empty()) throw ScenarioError(a.order_error);
  const auto crit = margins::parse_criterion(a.criterion);
  if (!crit) throw ScenarioError("--criterion: must be converged, contact or certificate, got " + a.criterion);
  a.o.criterion = *crit;
  if (!a.checks.empty()) {
    if (*crit != margins::Criterion::certificate) throw ScenarioError("--checks: needs --criterion certificate");
    a.o.checks = parse_checks(a.checks);
  }
  std::vector<margins::ParameterRange> ranges;
  for (const auto& [param, range] : a.params) {
    const margins::ParameterInfo info = margins::parameter_info(st, param);
    margins::ParameterRange r = info.range;
    if (!range.empty()) {
      try {
        r = margins::parse_range(param, range);
      } catch (const std::invalid_argument& e) {
        throw ScenarioError(e.what());
      }
    } else if (r.from == r.to) {
      throw ScenarioError("--param " + param + ": has no default range: give --range FROM:TO after it (its value in " +
                          st.model.source + " is " + shortest(info.nominal) + ")");
    }
    for (const auto& other : ranges)
      if (other.name == r.name) throw ScenarioError("--param " + r.name + ": given twice");
    ranges.push_back(r);
  }
  if (const std::string e = a.o.validate(); !e.empty()) throw ScenarioError("vff margins: " + e);
  if (roa::cluster::is_master()) prepare_out(a.out);
  Progress progress(progress_mode(a.progress), "vff margins: ");  // rank 0 only
  const margins::MarginsResult res = margins::find_margins(st, ranges, a.o, &progress);
  progress.finish();
  // Under MPI every rank holds the same result (roa/cluster.hpp); rank 0 alone writes it.
  if (!roa::cluster::is_master()) return res.all_start_pass ? kExitOk : kExitCheckFailed;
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
  std::printf("wrote %s/margins.json, %s/margins.html (%d runs, %.2f s, %s%d threads)\n", a.out.c_str(), a.out.c_str(),
              res.evaluations, res.wall_time_s,
              res.ranks > 1 ? (std::to_string(res.ranks) + " MPI ranks x ").c_str() : "", res.threads);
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
  MarginsArgs* args = a.get();
  sub->add_option_function<std::string>(
         "--param", [args](const std::string& p) { args->params.emplace_back(p, ""); },
         "a parameter: a numeric key of the scenario (camera.latency, …) or a derived error; with a default range: " +
             listed)
      ->required()
      ->trigger_on_parse();
  sub->add_option_function<std::string>(
         "--range",
         [args](const std::string& r) {
           if (args->params.empty()) {
             if (args->order_error.empty()) args->order_error = "--range " + r + ": comes before any --param (a --range belongs to the --param before it)";
           } else if (!args->params.back().second.empty()) {
             if (args->order_error.empty())
               args->order_error = "--range " + r + ": a second range for --param " + args->params.back().first;
           } else {
             args->params.back().second = r;
           }
         },
         "FROM:TO[:log|linear] of the --param before it (default: the parameter's listed range)")
      ->trigger_on_parse();
  sub->add_option("--set", a->sets, "KEY=VALUE: set a key of the scenario before the search (e.g. camera.pixel_noise=0)");
  sub->add_option("--criterion", a->criterion, "converged, contact or certificate")->capture_default_str();
  sub->add_option("--checks", a->checks, "with --criterion certificate: the checks that must pass, id,… (default all)");
  add_number(*sub, "--tol", a->o.tol, "converged: the error tolerance (default the scenario's certificate.convergence_tol)",
             0, 1e6, true);
  add_number(*sub, "--scan", a->o.scan, "values of the scan, both ends included (default 9)", 2, 1000);
  add_number(*sub, "--bisections", a->o.bisections, "bisection steps after the scan (default 8)", 0, 60);
  add_number(*sub, "--threads", a->o.threads, "threads (0: all cores; the result does not depend on it)", 0, 1024);
  add_number(*sub, "--output-dt", a->o.output_dt, "[s] output grid of each run (default 0.01)", 0, 1e6, true);
  sub->add_option("--out", a->out, "output directory (created)")->capture_default_str();
  add_progress_option(*sub, a->progress, "the scan, then each bracket as bisection narrows it");
  r.push_back({sub, [a] { return run_margins(*a); }, true});
}

}  // namespace vff::cli
