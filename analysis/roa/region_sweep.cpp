// The orchestration of `vff roa sweep` / `vff roa merge`: variants, one engine run each, the
// certified level, the summaries and their comparison.
#include "roa/region_sweep.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include "common/progress.hpp"
#include "roa/cluster.hpp"
#include "roa/initial.hpp"
#include "roa/runner.hpp"
#include "roa/sweep_dir.hpp"
#include "common/study.hpp"
#include "scenario/format.hpp"
#include "scenario/scenario.hpp"

namespace vff::roa {

// Moved unchanged from src/cli/cmd_roa.cpp (its body is to become a call of the scenario's
// override function).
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
  return reload_study(e, m.source + " with " + spec).model;
}

std::string slug(const std::string& spec) {
  std::string s;
  for (char c : spec) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
  return s;
}

CertifiedLevel certified_level(const Model& m, double c_override, const EstimatorRoaOptions& level, long prove_boxes,
                               int prove_threads, Progress* progress) {
  if (!std::isnan(c_override)) return {c_override, "--c-star", std::nullopt, std::nullopt};
  EstimatorRoa r = estimate_c_star(m, level, progress);
  const double c = r.c_star;
  std::optional<proof::ProofResult> proven;
  if (prove_boxes > 0 && r.outcome != EstimatorRoaOutcome::true_feature_behind_camera) {
    proof::ProofOptions po;
    po.c_hi = std::min(r.c_star, r.c_analytic);
    po.max_boxes = prove_boxes;
    po.threads = prove_threads;
    proven = proof::prove_estimator_level(proof::estimator_data(m), po, progress);
  }
  if (progress) progress->finish();
  return {c, "estimate_c_star", std::move(r), std::move(proven)};
}

std::string region_axes_error(const Model& m, const std::vector<Axis>& axes) {
  if (auto e = validate_axes(axes); !e.empty()) return e;
  if (axes.size() < 2) return "a region sweep needs 2 or 3 axes, got " + std::to_string(axes.size());
  return validate_axis_names(m, axes);
}

std::string RegionSweepOptions::validate() const {
  if (auto e = validate_axes(axes); !e.empty()) return "axes: " + e;
  if (axes.size() < 2) return "axes: a region sweep needs 2 or 3 axes, got " + std::to_string(axes.size());
  if (out_dir.empty()) return "out_dir is empty";
  if (threads < 0) return "threads: must be >= 0, got " + std::to_string(threads);
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count)
    return "shard: must be I/N with 0 <= I < N, got " + std::to_string(shard.index) + "/" + std::to_string(shard.count);
  if (!(output_dt > 0) || !std::isfinite(output_dt)) return "output_dt: must be > 0, got " + sig(output_dt, 17);
  if (max_steps < 1) return "max_steps: must be >= 1, got " + std::to_string(max_steps);
  if (!(convergence_tol > 0) || !std::isfinite(convergence_tol))
    return "convergence_tol: must be > 0, got " + sig(convergence_tol, 17);
  return level.validate();
}

const char* outcome_name(RegionSweepOutcome o) {
  switch (o) {
    case RegionSweepOutcome::sound: return "sound";
    case RegionSweepOutcome::violated: return "violated";
    case RegionSweepOutcome::interrupted: return "interrupted";
    case RegionSweepOutcome::shard_done: return "shard_done";
    case RegionSweepOutcome::worker: return "worker";
    case RegionSweepOutcome::incomplete: return "incomplete";
  }
  return "unknown";
}

std::string RegionSweepResult::brief() const {
  std::string s = std::string("region sweep: ") + outcome_name(outcome);
  if (!message.empty()) s += ": " + message;
  return s;
}

namespace {

void say(const RegionSweepOptions& opt, const std::string& line) {
  if (opt.log) opt.log(line);
}

void make_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create directory: " + ec.message());
}

LoopSweepOptions loop_options(const RegionSweepOptions& opt) {
  LoopSweepOptions lo;
  lo.output_dt = opt.output_dt;
  lo.max_steps = opt.max_steps;
  lo.convergence_tol = opt.convergence_tol;
  return lo;
}

SweepSummary summarise(const Model& m, const RegionSweepOptions& opt, std::vector<Sample> samples,
                       const LoopRunner& runner, const std::string& variant, std::optional<Throughput> throughput) {
  SweepSummaryInputs in;
  in.base = &m;
  in.axes = opt.axes;
  in.samples = std::move(samples);
  // The level's phases (sampling, refinements, the proof's boxes) on the sweep's progress.
  Progress progress(opt.progress, "vff roa sweep: c*: ");
  in.level = certified_level(m, opt.c_star, opt.level, opt.prove_boxes, opt.prove_threads, &progress);
  in.tol = runner.tolerance();
  in.output_dt = opt.output_dt;
  in.variant = variant;
  in.throughput = std::move(throughput);
  return summarise_sweep(in);
}

/// The verdict over the main sweep and its variants, and their comparison.
void conclude(RegionSweepResult& R) {
  R.comparison = compare_sweeps(R.main, R.variants);
  bool sound = R.main.soundness.sound();
  for (const SweepSummary& v : R.variants) sound = sound && v.soundness.sound();
  R.outcome = sound ? RegionSweepOutcome::sound : RegionSweepOutcome::violated;
  R.message = sound ? "every sampled level set passes the sampled soundness check" : "a sampled level set is violated";
}

void check_options(const Model& base, const RegionSweepOptions& opt) {
  if (auto e = region_axes_error(base, opt.axes); !e.empty()) throw ScenarioError("--axis: " + e);
  if (auto e = opt.validate(); !e.empty()) throw ScenarioError("roa sweep options: " + e);
}

SweepOrigin origin_of(const Model& m, const RegionSweepOptions& opt, const Shard& shard) {
  return make_origin(m, opt.axes, samples_header(opt.axes, loop_extra_columns()), opt.output_dt, opt.max_steps, shard);
}

void remove_sweep_files(const std::string& csv) {
  for (const std::string& f : {csv, timing_path_for(csv), origin_path_for(csv)}) std::filesystem::remove(f);
}

/// Before a sweep appends to csv: resuming an existing csv needs its recorded origin to be
/// of this sweep and shard; otherwise the old files go and `now` is recorded first.
void prepare_csv(const std::string& csv, const SweepOrigin& now, bool resume) {
  if (resume && std::filesystem::exists(csv)) {
    const std::string again = "; use another --out, or --no-resume to start again";
    const auto rec = read_origin(csv);
    if (!rec) throw std::invalid_argument(csv + ": cannot resume: no " + origin_path_for(csv) + " records which sweep made it" + again);
    if (auto d = origin_difference(*rec, now); !d.empty())
      throw std::invalid_argument(csv + ": cannot resume: made by another sweep: " + d + again);
    if (rec->shard.index != now.shard.index || rec->shard.count != now.shard.count)
      throw std::invalid_argument(csv + ": cannot resume: shard " + std::to_string(rec->shard.index) + "/" +
                                  std::to_string(rec->shard.count) + " recorded, " + std::to_string(now.shard.index) + "/" +
                                  std::to_string(now.shard.count) + " now" + again);
    return;
  }
  remove_sweep_files(csv);
  write_origin(csv, now);
}

std::string shard_name(const Shard& s) { return std::to_string(s.index) + "/" + std::to_string(s.count); }

/// The inputs of a merge: each recorded as a shard of this sweep (`now`), all of one N,
/// none twice, and all N of them.
void check_shard_set(const std::vector<std::string>& csvs, const SweepOrigin& now) {
  std::map<int, std::string> by_index;
  int count = 0;
  for (const std::string& path : csvs) {
    const auto rec = read_origin(path);
    if (!rec)
      throw std::invalid_argument(path + ": no " + origin_path_for(path) +
                                  " records which sweep it is of (merge the samples.csv that vff roa sweep wrote, with its "
                                  "origin file beside it)");
    if (auto d = origin_difference(*rec, now); !d.empty())
      throw std::invalid_argument(path + ": a shard of another sweep: " + d);
    if (count == 0) count = rec->shard.count;
    if (rec->shard.count != count)
      throw std::invalid_argument(path + ": is shard " + shard_name(rec->shard) + " but " + by_index.begin()->second +
                                  " is shard " + shard_name({by_index.begin()->first, count}) +
                                  ": the shards of one sweep share N (overlapping shards)");
    const auto [it, fresh] = by_index.emplace(rec->shard.index, path);
    if (!fresh)
      throw std::invalid_argument(path + " and " + it->second + " are both shard " + shard_name(rec->shard) +
                                  " (overlapping shards)");
  }
  if (static_cast<int>(by_index.size()) == count) return;
  std::string missing, given;
  for (int i = 0; i < count; ++i) {  // appended, not concatenated: GCC 12 warns (-Wrestrict) on the temporaries
    std::string& list = by_index.count(i) ? given : missing;
    list += ' ';
    list += shard_name({i, count});
  }
  throw std::invalid_argument("incomplete shard set: missing" + missing + " (given" + given + ")");
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec);
}

/// An MPI rank other than 0: the same sweeps, in the same order, computed for rank 0.
RegionSweepResult work_region_sweep(const std::vector<std::pair<std::string, Model>>& models,
                                    const RegionSweepOptions& opt, int threads) {
  RegionSweepResult R;
  R.outcome = RegionSweepOutcome::worker;
  for (const auto& [variant, m] : models) {
    LoopRunner runner(m, opt.axes, loop_options(opt), threads);
    SweepOptions so;
    so.axes = opt.axes;
    so.threads = threads;
    so.extra_columns = loop_extra_columns();
    so.stop = opt.stop;
    so.identity = origin_of(m, opt, opt.shard).hash();
    R.runs.push_back(run_sweep(so, runner.runner()));
  }
  return R;
}

}  // namespace

RegionSweepResult run_region_sweep(const Model& base, const RegionSweepOptions& opt) {
  check_options(base, opt);
  std::vector<std::pair<std::string, Model>> models = {{"", base}};
  for (const auto& spec : opt.compare) models.emplace_back(spec, variant_model(base, spec));
  const int threads = resolve_threads(opt.threads);
  if (!cluster::is_master()) return work_region_sweep(models, opt, threads);
  // Every directory of the sweep is locked for the whole run, and checked (resume) or
  // cleared before any sample is computed.
  std::vector<std::unique_ptr<DirectoryLock>> locks;
  for (const auto& [variant, m] : models) {
    const std::string dir = variant.empty() ? opt.out_dir : opt.out_dir + "/" + slug(variant);
    make_directory(dir);
    locks.push_back(std::make_unique<DirectoryLock>(dir, "vff roa sweep"));
    prepare_csv(dir + "/samples.csv", origin_of(m, opt, opt.shard), opt.resume);
  }

  RegionSweepResult R;
  for (const auto& [variant, m] : models) {
    const std::string dir = variant.empty() ? opt.out_dir : opt.out_dir + "/" + slug(variant);
    LoopRunner runner(m, opt.axes, loop_options(opt), threads);
    SweepOptions so;
    so.axes = opt.axes;
    so.threads = threads;
    so.shard = opt.shard;
    so.csv_path = dir + "/samples.csv";
    so.resume = opt.resume;
    so.progress = opt.progress;
    so.extra_columns = loop_extra_columns();
    so.stop = opt.stop;
    so.identity = origin_of(m, opt, opt.shard).hash();
    say(opt, "sweep" + std::string(variant.empty() ? "" : " with ") + variant + ": " +
                 std::to_string(grid_size(opt.axes)) + " samples on " +
                 (cluster::distributed() ? std::to_string(cluster::size()) + " MPI ranks x " : std::string()) +
                 std::to_string(threads) + " threads -> " +
                 so.csv_path);
    SweepResult r = run_sweep(so, runner.runner());
    say(opt, r.full());
    if (r.outcome == SweepOutcome::interrupted) {
      R.outcome = RegionSweepOutcome::interrupted;
      R.message = "run the same command again to resume from " + so.csv_path;
      R.runs.push_back(std::move(r));
      return R;
    }
    if (opt.shard.count > 1) {
      say(opt, "shard " + std::to_string(opt.shard.index) + "/" + std::to_string(opt.shard.count) +
                   " done: join the shards with `vff roa merge` for the region and the report");
      R.runs.push_back(std::move(r));
      continue;
    }
    SweepSummary s = summarise(m, opt, r.samples, runner, variant, throughput_of(r));
    if (variant.empty()) R.main = std::move(s);
    else R.variants.push_back(std::move(s));
    R.runs.push_back(std::move(r));
  }
  if (opt.shard.count > 1) {
    R.outcome = RegionSweepOutcome::shard_done;
    R.message = "shard " + std::to_string(opt.shard.index) + "/" + std::to_string(opt.shard.count) + " done";
    return R;
  }
  conclude(R);
  return R;
}

RegionSweepResult merge_region_sweep(const Model& base, const RegionSweepOptions& opt,
                                     const std::vector<std::string>& shard_csvs) {
  check_options(base, opt);
  make_directory(opt.out_dir);
  const DirectoryLock lock(opt.out_dir, "vff roa merge");
  const std::string csv = opt.out_dir + "/samples.csv";
  const SweepOrigin now = origin_of(base, opt, Shard{});
  MergeResult mr;
  try {
    check_shard_set(shard_csvs, now);
    // The files of another sweep in the output directory go first (not an input: they were checked).
    if (std::none_of(shard_csvs.begin(), shard_csvs.end(), [&](const std::string& p) { return same_file(p, csv); }))
      remove_sweep_files(csv);
    write_origin(csv, now);
    mr = merge_shards(shard_csvs, csv, opt.axes);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(std::string("merge: ") + e.what());
  }
  say(opt, mr.message);
  RegionSweepResult R;
  if (!mr.complete()) {
    R.outcome = RegionSweepOutcome::incomplete;
    R.missing = mr.missing;
    R.message = std::to_string(mr.missing) + " samples of the grid have no row yet; the region needs all of them";
    return R;
  }
  const std::vector<Sample> samples = read_samples(csv, opt.axes, loop_extra_columns());
  const LoopRunner runner(base, opt.axes, loop_options(opt), 1);
  R.main = summarise(base, opt, samples, runner, "", std::nullopt);
  conclude(R);
  return R;
}

}  // namespace vff::roa
