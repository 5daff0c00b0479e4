// vff roa estimator SCENARIO [--out DIR] [--seed S] [--samples N] [--progress auto|on|off]
// vff roa sweep SCENARIO --axis NAME:MIN:MAX:COUNT [--axis …] [--out DIR] [--threads N]
//               [--shard I/N] [--compare KEY=VALUE …] [--c-star C] [--output-dt DT]
//               [--no-resume] [--progress auto|on|off]
// vff roa merge SCENARIO --axis … --out DIR [--c-star C] [--output-dt DT] [--max-steps N] SHARD_CSV…
// (sweep and merge refuse a directory in use, a resume or shards of another sweep: roa/sweep_dir.hpp)
// (MODEL.md §9; analysis/roa; the report is reports/roa_report.)
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <thread>

#include "commands.hpp"
#include "control/gain_layout.hpp"
#include "proof/estimator_proof.hpp"
#include "roa/cluster.hpp"
#include "roa/estimator.hpp"
#include "roa/region_sweep.hpp"
#include "roa_report.hpp"
#include "scenario/format.hpp"
#include "scenario/number.hpp"
#include "scenario/scenario.hpp"

namespace vff::cli {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxInt = 2147483647;          ///< 2^31 - 1
constexpr double kMaxExact = 9007199254740992;  ///< 2^53
constexpr double kMaxThreads = 1024;

std::atomic<bool> g_stop{false};
extern "C" void on_sigint(int) { g_stop = true; }

/// The flags of the roa subcommands. Defaults are the options structs' own initialisers.
struct RoaArgs {
  ScenarioArgs sc;
  roa::RegionSweepOptions o;  ///< --out, --threads, --compare, --c-star, --output-dt, --max-steps; o.level: --seed, --samples
  std::vector<std::string> axes;
  std::string shard = "0/1";  ///< roa::Shard{}
  bool no_resume = false;
  std::string progress = "auto";
  OutputArgs output;  ///< sweep, merge: samples.mat / samples.h5 besides samples.csv
  std::string map = "cells";  ///< sweep, merge: the slice map's samples as cells or dots
  std::vector<std::string> shards;  ///< merge
  proof::ProofOptions proof;        ///< estimator: --prove-depth, --prove-boxes, --threads
  bool no_prove = false;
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
  if (auto e = roa::region_axes_error(m, axes); !e.empty()) throw ScenarioError("--axis: " + e);
  // A gain axis sweeps the controller's gains: each value must be a gain the scenario accepts
  // (models/README.md: in (0, 1e6]); lambda_d a set point >= 0.
  for (const roa::Axis& ax : axes) {
    const std::string base = ax.name.substr(0, ax.name.find('.'));
    const std::string head = "--axis: axis \"" + ax.name + "\": ";
    if (gain_group_from_name(base) && !(ax.min > 0 && ax.max <= kMaxGain))
      throw ScenarioError(head + "a gain axis must lie in (0, " + shortest(kMaxGain) + "], got MIN = " +
                          shortest(ax.min) + ", MAX = " + shortest(ax.max));
    if (base == "lambda_d" && !(ax.min >= 0))
      throw ScenarioError(head + "lambda_d must be >= 0, got MIN = " + shortest(ax.min));
  }
  return axes;
}

/// The sweep's own output grid is bounded like the scenario's (models/README.md "Limits").
void check_sweep_output_dt(const Model& m, double output_dt) {
  const std::string excess = output_size_excess("each run", "simulation.t_end", m.sim.t_end, "--output-dt", output_dt,
                                                m.plant.contact.max_events);
  if (!excess.empty()) throw ScenarioError("--output-dt: " + excess);
}

/// --shard: I/N, or `auto` from the Slurm job array's environment (docs/cluster.md).
roa::Shard shard_of(const std::string& spec) {
  if (spec != "auto") {
    try {
      return roa::parse_shard(spec);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(std::string("--shard: ") + e.what());
    }
  }
  const auto env = [](const char* name, bool required) -> std::optional<long long> {
    const char* v = std::getenv(name);
    if (!v) {
      if (required)
        throw ScenarioError(std::string("--shard auto: ") + name +
                            " is not set (not a task of a Slurm job array: sbatch --array=0-N; or give --shard I/N)");
      return std::nullopt;
    }
    const std::optional<double> x = parse_number(v);
    if (!x || *x != std::floor(*x) || std::fabs(*x) > kMaxInt)
      throw ScenarioError(std::string("--shard auto: ") + name + " is not an integer: \"" + v + "\"");
    return static_cast<long long>(*x);
  };
  const long long id = *env("SLURM_ARRAY_TASK_ID", true), count = *env("SLURM_ARRAY_TASK_COUNT", true);
  const long long min = env("SLURM_ARRAY_TASK_MIN", false).value_or(0), step = env("SLURM_ARRAY_TASK_STEP", false).value_or(1);
  // Task ids MIN, MIN+STEP, …: the shard index is the task's position in the array.
  if (step < 1 || id < min || (id - min) % step != 0 || (id - min) / step >= count)
    throw ScenarioError("--shard auto: task " + std::to_string(id) + " is not one of the " + std::to_string(count) +
                        " tasks " + std::to_string(min) + ", " + std::to_string(min + step) +
                        ", … of the array (a job array with gaps, e.g. --array=0,3,7, cannot be sharded: use 0-N)");
  return roa::Shard{static_cast<int>((id - min) / step), static_cast<int>(count)};
}

roa::RegionSweepOptions sweep_options(const RoaArgs& a, const Study& st) {
  const Model& m = st.model;
  // A sampled, delayed or noisy camera runs (its parameters may be axes); the estimator's level
  // c* and the estimator-only columns are the paper's continuous camera's (MODEL.md §9).
  require_paper_world(m, "vff roa sweep", false);
  roa::RegionSweepOptions o = a.o;
  o.convergence_tol = st.cert.convergence_tol;
  o.prove_threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  check_sweep_output_dt(m, o.output_dt);
  o.axes = parse_axes(a.axes, m);
  o.shard = shard_of(a.shard);
  o.resume = !a.no_resume;
  o.progress = progress_mode(a.progress);
  o.stop = &g_stop;
  o.log = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  if (!roa::cluster::is_master()) o.log = nullptr;  // under MPI only rank 0 speaks (progress_mode: off)
  return o;
}

int exit_status(const roa::RegionSweepResult& r) {
  switch (r.outcome) {
    case roa::RegionSweepOutcome::sound: return kExitOk;
    case roa::RegionSweepOutcome::shard_done: return kExitOk;
    case roa::RegionSweepOutcome::violated: return kExitCheckFailed;
    case roa::RegionSweepOutcome::incomplete: return kExitCheckFailed;
    case roa::RegionSweepOutcome::interrupted: return 130;
    case roa::RegionSweepOutcome::worker: return kExitOk;  // rank 0's status is the command's (main)
  }
  return kExitCheckFailed;
}

int run_estimator(const RoaArgs& a) {
  const Model m = load_with_overrides(loop_b(a.sc)).model;
  require_paper_world(m, "vff roa estimator");
  if (auto e = a.o.level.validate(); !e.empty()) throw ScenarioError(e);
  prepare_out(a.o.out_dir);
  Progress progress(progress_mode(a.progress), "vff roa estimator: ");
  const roa::EstimatorRoa r = roa::estimate_c_star(m, a.o.level, &progress);
  // The proven lower level below the sampled upper one (MODEL.md §9, "The proven level").
  std::optional<proof::ProofResult> proven;
  if (!a.no_prove && r.outcome != roa::EstimatorRoaOutcome::true_feature_behind_camera) {
    proof::ProofOptions po = a.proof;
    po.c_hi = std::min(r.c_star, r.c_analytic);
    proven = proof::prove_estimator_level(proof::estimator_data(m), po, &progress);
  }
  progress.finish();
  std::fputs(reports::write_estimator_outputs(a.o.out_dir, r, proven ? &*proven : nullptr).c_str(), stdout);
  return kExitOk;
}

/// Prints what the outcome of a region sweep asks for and writes its report.
int report(const roa::RegionSweepResult& r, const std::string& out, const reports::Formats& formats, bool dots) {
  if (r.outcome == roa::RegionSweepOutcome::interrupted) std::printf("interrupted: %s\n", r.message.c_str());
  if (r.outcome == roa::RegionSweepOutcome::incomplete) std::fprintf(stderr, "vff: merge: %s\n", r.message.c_str());
  if (r.summarised()) std::fputs(reports::write_region_outputs(out, r, formats, dots).c_str(), stdout);
  return exit_status(r);
}

int run_sweep_cmd(const RoaArgs& a) {
  const Study st = load_with_overrides(loop_b(a.sc));
  const Model& base = st.model;
  const roa::RegionSweepOptions o = sweep_options(a, st);
  if (roa::cluster::is_master()) prepare_out(a.o.out_dir);
  std::signal(SIGINT, on_sigint);
  std::signal(SIGTERM, on_sigint);
  const roa::RegionSweepResult r = roa::run_region_sweep(base, o);
  if (!roa::cluster::is_master()) return exit_status(r);
  return report(r, a.o.out_dir, a.output.parsed(), a.map == "dots");
}

int run_merge(const RoaArgs& a) {
  const Study st = load_with_overrides(loop_b(a.sc));
  const Model& m = st.model;
  const roa::RegionSweepOptions o = sweep_options(a, st);
  prepare_out(a.o.out_dir);
  return report(roa::merge_region_sweep(m, o, a.shards), a.o.out_dir, a.output.parsed(), a.map == "dots");
}

void add_estimator_options(CLI::App& sub, RoaArgs& a) {
  add_number(sub, "--seed", a.o.level.seed, "seed of the estimator's sampling design", 0, kMaxExact)
      ->default_str(std::to_string(a.o.level.seed));
  add_number(sub, "--samples", a.o.level.samples, "points of the estimator's sampling design", 1, kMaxInt)
      ->default_str(std::to_string(a.o.level.samples));
}

void add_sweep_options(CLI::App& sub, RoaArgs& a) {
  sub.add_option("--axis", a.axes, "NAME:MIN:MAX:COUNT, 2 or 3 times (names: theta_ee, p_ee_x, p_ee_y, p_ee_norm, "
                                    "p_ee_angle, theta_ec, p_ec_x, p_ec_y, K_e, K_c.1, …, or a scenario parameter such as "
                                    "camera.latency or focal_error; see analysis/roa/initial.hpp)")
      ->required();
  add_number(sub, "--c-star", a.o.c_star, "the level c* of the estimator set instead of estimating it (e.g. to test the sampled soundness check)",
             0, kInf);
  add_number(sub, "--output-dt", a.o.output_dt, "[s] grid on which each run is checked", 0, kInf, true)
      ->default_str(shortest(a.o.output_dt));
  add_number(sub, "--max-steps", a.o.max_steps, "integrator steps per run (more: failed:too_many_steps)", 1, kMaxExact)
      ->default_str(std::to_string(a.o.max_steps));
  add_number(sub, "--prove-boxes", a.o.prove_boxes,
             "boxes of the proof of the lower level c_lo below the estimated c* (0: no proof; not with --c-star)", 0, kMaxExact)
      ->default_str(std::to_string(a.o.prove_boxes));
}

}  // namespace

void register_roa(CLI::App& app, Registry& r) {
  auto a = std::make_shared<RoaArgs>();
  CLI::App* roa = app.add_subcommand("roa", "regions of attraction of the small-angle assumption (MODEL.md §9)");
  roa->require_subcommand(1);

  CLI::App* est = roa->add_subcommand("estimator", "the estimator level c*: sampled (an upper bound) and proven (a lower bound); writes estimator.json");
  add_scenario_options(*est, a->sc);
  est->add_option("--out", a->o.out_dir, "output directory (created)")->capture_default_str();
  add_estimator_options(*est, *a);
  add_number(*est, "--prove-depth", a->proof.max_depth, "bisections of a box in the proof of the lower level c_lo", 0, 200)
      ->default_str(std::to_string(a->proof.max_depth));
  add_number(*est, "--prove-boxes", a->proof.max_boxes, "boxes the proof evaluates at most", 1, kMaxExact)
      ->default_str(std::to_string(a->proof.max_boxes));
  add_number(*est, "--threads", a->proof.threads, "threads of the proof (its result does not depend on them)", 1, kMaxThreads)
      ->default_str(std::to_string(a->proof.threads));
  est->add_flag("--no-prove", a->no_prove, "skip the proof of c_lo (the sampled c* only)");
  add_progress_option(*est, a->progress, "the phases: sampling, refinement, the proof's stages and boxes");
  r.push_back({est, [a] { return run_estimator(*a); }});

  CLI::App* sw = roa->add_subcommand("sweep", "label loop-(B) runs over a grid of initial conditions; writes "
                                              "samples.csv, roa.json, roa.html");
  add_scenario_options(*sw, a->sc);
  sw->add_option("--out", a->o.out_dir, "output directory (created; an existing samples.csv is resumed)")->capture_default_str();
  add_sweep_options(*sw, *a);
  add_estimator_options(*sw, *a);
  add_number(*sw, "--threads", a->o.threads, "worker threads (0: all cores)", 0, kMaxThreads);
  sw->add_option("--shard", a->shard,
                 "I/N: compute only the samples with index % N == I; auto: I and N of the Slurm job array "
                 "(SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT)")
      ->capture_default_str();
  sw->add_option("--compare", a->o.compare,
                 "KEY=VALUE: sweep the scenario with this change too and compare, e.g. "
                 "controller.project_in_free_flight=false");
  sw->add_flag("--no-resume", a->no_resume, "start a new samples.csv instead of resuming");
  sw->add_option("--map", a->map, "the slice map in roa.html: cells (each sample's grid cell filled with its label's colour) or dots")
      ->check(CLI::IsMember({"cells", "dots"}))
      ->capture_default_str();
  add_output_options(*sw, a->output, "the samples (samples.csv, the sweep's journal, is always written)", false);
  add_progress_option(*sw, a->progress, "samples done, samples/s, ETA");
  r.push_back({sw, [a] { return run_sweep_cmd(*a); }, true});

  CLI::App* mg = roa->add_subcommand("merge", "join the samples.csv of shards into one sweep; writes roa.json, roa.html");
  add_scenario_options(*mg, a->sc);
  mg->add_option("--out", a->o.out_dir, "output directory (created)")->required();
  add_sweep_options(*mg, *a);
  add_estimator_options(*mg, *a);
  mg->add_option("shards", a->shards, "samples.csv of each shard")->required()->check(CLI::ExistingFile);
  mg->add_option("--map", a->map, "the slice map in roa.html: cells (each sample's grid cell filled with its label's colour) or dots")
      ->check(CLI::IsMember({"cells", "dots"}))
      ->capture_default_str();
  add_output_options(*mg, a->output, "the samples (samples.csv is always written)", false);
  r.push_back({mg, [a] { return run_merge(*a); }});
}

}  // namespace vff::cli
