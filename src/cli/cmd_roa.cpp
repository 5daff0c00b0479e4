// vff roa estimator SCENARIO [--out DIR] [--seed S] [--samples N]
// vff roa sweep SCENARIO --axis NAME:MIN:MAX:COUNT [--axis …] [--out DIR] [--threads N]
//               [--shard I/N] [--compare KEY=VALUE …] [--c-star C] [--output-dt DT]
//               [--no-resume] [--progress auto|on|off]
// vff roa merge SCENARIO --axis … --out DIR [--c-star C] SHARD_CSV…
// (MODEL.md §9; analysis/roa; the report is reports/roa_report.)
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <yaml-cpp/yaml.h>

#include "commands.hpp"
#include "output.hpp"
#include "roa/estimator.hpp"
#include "roa/initial.hpp"
#include "roa/runner.hpp"
#include "roa/summary.hpp"
#include "roa_report.hpp"
#include "scenario/scenario.hpp"

namespace vff::cli {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_sigint(int) { g_stop = true; }

struct RoaArgs {
  ScenarioArgs sc;
  std::string out = "vff-roa";
  // estimator
  std::uint64_t seed = 1;
  int samples = 4096;
  // sweep
  std::vector<std::string> axes;
  int threads = 0;
  std::string shard = "0/1";
  std::vector<std::string> compare;
  double c_star = std::numeric_limits<double>::quiet_NaN();
  double output_dt = 0.01;
  long max_steps = 20000;
  bool no_resume = false;
  std::string progress = "auto";
  // merge
  std::vector<std::string> shards;
};

ScenarioArgs loop_b(ScenarioArgs sc) {
  sc.model = "B";
  return sc;
}

std::vector<roa::Axis> parse_axes(const std::vector<std::string>& specs, const Model& m) {
  std::vector<roa::Axis> axes;
  try {
    for (const auto& s : specs) axes.push_back(roa::parse_axis(s));
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(std::string("--axis: ") + e.what());
  }
  if (auto e = roa::validate_axes(axes); !e.empty()) throw ScenarioError("--axis: " + e);
  if (axes.size() < 2) throw ScenarioError("--axis: a region sweep needs 2 or 3 axes, got " + std::to_string(axes.size()));
  if (auto e = roa::validate_axis_names(m, axes); !e.empty()) throw ScenarioError("--axis: " + e);
  return axes;
}

/// The scenario with KEY=VALUE applied (KEY a dotted path of the scenario, VALUE a YAML
/// scalar), validated by the loader like a key in the file.
Model variant_model(const Model& m, const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError("--compare \"" + spec + "\": expected KEY=VALUE, e.g. controller.project_in_free_flight=false");
  nlohmann::json e = m.echo;
  try {
    apply_override(e, spec.substr(0, eq), spec.substr(eq + 1));
  } catch (const ScenarioError& x) {
    throw ScenarioError("--compare \"" + spec + "\": " + x.what());
  }
  return load_scenario_string(e.dump(), m.source + " with " + spec);
}

std::string slug(const std::string& spec) {
  std::string s;
  for (char c : spec) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
  return s;
}

struct Level {
  double c = 0;
  std::string source;
  nlohmann::json doc;
};

Level certified_level(const Model& m, double c_override, std::uint64_t seed, int samples) {
  if (!std::isnan(c_override)) return {c_override, "--c-star", nullptr};
  roa::EstimatorRoaOptions o;
  o.seed = seed;
  o.samples = samples;
  const roa::EstimatorRoa r = roa::estimate_c_star(m, o);
  return {r.c_star, "estimate_c_star", roa::to_json(r)};
}

int run_estimator(const RoaArgs& a) {
  const Model m = load_with_overrides(loop_b(a.sc));
  roa::EstimatorRoaOptions o;
  o.seed = a.seed;
  o.samples = a.samples;
  if (auto e = o.validate(); !e.empty()) throw ScenarioError(e);
  const roa::EstimatorRoa r = roa::estimate_c_star(m, o);
  reports::ensure_directory(a.out);
  reports::write_json(a.out + "/estimator.json", roa::to_json(r));
  std::fputs(r.full().c_str(), stdout);
  std::printf("\nwrote %s/estimator.json\n", a.out.c_str());
  return kExitOk;
}

/// Summary of one finished sweep directory.
nlohmann::json summarise(const Model& m, const std::vector<roa::Axis>& axes, const std::vector<roa::Sample>& samples,
                         const Level& lvl, const roa::LoopRunner& runner, double output_dt, const std::string& variant,
                         nlohmann::json throughput) {
  roa::SweepSummaryInputs in;
  in.base = &m;
  in.axes = axes;
  in.samples = samples;
  in.c_star = lvl.c;
  in.c_source = lvl.source;
  in.estimator = lvl.doc;
  in.tol = runner.tolerance();
  in.output_dt = output_dt;
  in.variant = variant;
  in.throughput = std::move(throughput);
  return roa::sweep_summary(in);
}

int finish(const std::string& out, nlohmann::json doc, const std::vector<nlohmann::json>& variants) {
  doc["variants"] = variants;
  doc["comparison"] = reports::compare_sweeps(doc, variants);
  reports::write_json(out + "/roa.json", doc);
  reports::write_roa_report(out, doc);
  std::printf("%s", reports::roa_brief(doc).c_str());
  std::printf("wrote %s/roa.html, %s/roa.json, %s/samples.csv\n", out.c_str(), out.c_str(), out.c_str());
  bool sound = doc["soundness"]["sound"].get<bool>();
  for (const auto& v : variants) sound = sound && v["soundness"]["sound"].get<bool>();
  return sound ? kExitOk : kExitCheckFailed;
}

int run_sweep_cmd(const RoaArgs& a) {
  const Model base = load_with_overrides(loop_b(a.sc));
  const std::vector<roa::Axis> axes = parse_axes(a.axes, base);
  roa::Shard shard;
  try {
    shard = roa::parse_shard(a.shard);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(std::string("--shard: ") + e.what());
  }
  std::vector<std::pair<std::string, Model>> runs = {{"", base}};
  for (const auto& spec : a.compare) runs.emplace_back(spec, variant_model(base, spec));
  const int threads = roa::resolve_threads(a.threads);
  reports::ensure_directory(a.out);
  std::signal(SIGINT, on_sigint);
  std::signal(SIGTERM, on_sigint);

  nlohmann::json main_doc;
  std::vector<nlohmann::json> variant_docs;
  for (const auto& [variant, m] : runs) {
    const std::string dir = variant.empty() ? a.out : a.out + "/" + slug(variant);
    reports::ensure_directory(dir);
    roa::LoopSweepOptions lo;
    lo.output_dt = a.output_dt;
    lo.max_steps = a.max_steps;
    roa::LoopRunner runner(m, axes, lo, threads);
    roa::SweepOptions so;
    so.axes = axes;
    so.threads = threads;
    so.shard = shard;
    so.csv_path = dir + "/samples.csv";
    so.resume = !a.no_resume;
    so.progress = a.progress == "on" ? roa::ProgressMode::on
                  : a.progress == "off" ? roa::ProgressMode::off
                                        : roa::ProgressMode::automatic;
    so.extra_columns = roa::loop_extra_columns();
    so.stop = &g_stop;
    std::printf("sweep%s%s: %lld samples on %d threads -> %s\n", variant.empty() ? "" : " with ", variant.c_str(),
                static_cast<long long>(roa::grid_size(axes)), threads, so.csv_path.c_str());
    std::fflush(stdout);
    const roa::SweepResult r = roa::run_sweep(so, runner.runner());
    std::printf("%s\n", r.full().c_str());
    if (r.outcome == roa::SweepOutcome::interrupted) {
      std::printf("interrupted: run the same command again to resume from %s\n", so.csv_path.c_str());
      return 130;
    }
    if (shard.count > 1) {
      std::printf("shard %d/%d done: join the shards with `vff roa merge` for the region and the report\n", shard.index,
                  shard.count);
      continue;
    }
    const Level lvl = certified_level(m, a.c_star, a.seed, a.samples);
    const double rate = r.wall_time_s > 0 ? static_cast<double>(r.computed) / r.wall_time_s : 0.0;
    nlohmann::json tp = {{"threads", r.threads},
                         {"computed", r.computed},
                         {"resumed", r.resumed},
                         {"wall_time_s", r.wall_time_s},
                         {"runner_time_s", r.runner_time_s},
                         {"samples_per_s", rate},
                         {"hardware_threads", roa::resolve_threads(0)}};
    nlohmann::json doc = summarise(m, axes, r.samples, lvl, runner, a.output_dt, variant, tp);
    if (variant.empty()) main_doc = std::move(doc);
    else variant_docs.push_back(std::move(doc));
  }
  if (shard.count > 1) return kExitOk;
  return finish(a.out, std::move(main_doc), variant_docs);
}

int run_merge(const RoaArgs& a) {
  const Model m = load_with_overrides(loop_b(a.sc));
  const std::vector<roa::Axis> axes = parse_axes(a.axes, m);
  reports::ensure_directory(a.out);
  const std::string csv = a.out + "/samples.csv";
  roa::MergeResult mr;
  try {
    mr = roa::merge_shards(a.shards, csv, axes);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(std::string("merge: ") + e.what());
  }
  std::printf("%s\n", mr.message.c_str());
  if (!mr.complete()) {
    std::fprintf(stderr, "vff: merge: %lld samples of the grid have no row yet; the region needs all of them\n",
                 static_cast<long long>(mr.missing));
    return kExitCheckFailed;
  }
  const std::vector<roa::Sample> samples = roa::read_samples(csv, axes, roa::loop_extra_columns());
  roa::LoopSweepOptions lo;
  lo.output_dt = a.output_dt;
  lo.max_steps = a.max_steps;
  const roa::LoopRunner runner(m, axes, lo, 1);
  const Level lvl = certified_level(m, a.c_star, a.seed, a.samples);
  return finish(a.out, summarise(m, axes, samples, lvl, runner, a.output_dt, "", nullptr), {});
}

void add_estimator_options(CLI::App& sub, RoaArgs& a) {
  sub.add_option("--seed", a.seed, "seed of the estimator's sampling design")->capture_default_str();
  sub.add_option("--samples", a.samples, "points of the estimator's sampling design")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

void add_sweep_options(CLI::App& sub, RoaArgs& a) {
  sub.add_option("--axis", a.axes, "NAME:MIN:MAX:COUNT, 2 or 3 times (names: theta_ee, p_ee_x, p_ee_y, p_ee_norm, "
                                    "p_ee_angle, theta_ec, p_ec_x, p_ec_y, K_e, K_c.1, …; see analysis/roa/initial.hpp)")
      ->required();
  sub.add_option("--c-star", a.c_star, "level of the certified set instead of estimating it (e.g. to test soundness)");
  sub.add_option("--output-dt", a.output_dt, "[s] grid on which each run is checked")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  sub.add_option("--max-steps", a.max_steps, "integrator steps per run (more: failed:too_many_steps)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

}  // namespace

void register_roa(CLI::App& app, Registry& r) {
  auto a = std::make_shared<RoaArgs>();
  CLI::App* roa = app.add_subcommand("roa", "regions of attraction of the small-angle assumption (MODEL.md §9)");
  roa->require_subcommand(1);

  CLI::App* est = roa->add_subcommand("estimator", "the certified estimator level c*; writes estimator.json");
  add_scenario_options(*est, a->sc);
  est->add_option("--out", a->out, "output directory (created)")->capture_default_str();
  add_estimator_options(*est, *a);
  r.push_back({est, [a] { return run_estimator(*a); }});

  CLI::App* sw = roa->add_subcommand("sweep", "label loop-(B) runs over a grid of initial conditions; writes "
                                              "samples.csv, roa.json, roa.html");
  add_scenario_options(*sw, a->sc);
  sw->add_option("--out", a->out, "output directory (created; an existing samples.csv is resumed)")->capture_default_str();
  add_sweep_options(*sw, *a);
  add_estimator_options(*sw, *a);
  sw->add_option("--threads", a->threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sw->add_option("--shard", a->shard, "I/N: compute only the samples with index % N == I")->capture_default_str();
  sw->add_option("--compare", a->compare,
                 "KEY=VALUE: sweep the scenario with this change too and compare, e.g. "
                 "controller.project_in_free_flight=false");
  sw->add_flag("--no-resume", a->no_resume, "start a new samples.csv instead of resuming");
  sw->add_option("--progress", a->progress, "progress bar on stderr")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  r.push_back({sw, [a] { return run_sweep_cmd(*a); }});

  CLI::App* mg = roa->add_subcommand("merge", "join the samples.csv of shards into one sweep; writes roa.json, roa.html");
  add_scenario_options(*mg, a->sc);
  mg->add_option("--out", a->out, "output directory (created)")->required();
  add_sweep_options(*mg, *a);
  add_estimator_options(*mg, *a);
  mg->add_option("shards", a->shards, "samples.csv of each shard")->required()->check(CLI::ExistingFile);
  r.push_back({mg, [a] { return run_merge(*a); }});
}

}  // namespace vff::cli
