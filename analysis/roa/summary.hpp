// What a finished sweep says (MODEL.md §9): label counts, the converged regions as geometry,
// the certified estimator set {E(g_ee(0)) < c*} in the same slice, the soundness check of
// what that certificate claims, and the conservativeness ratio. A typed SweepSummary;
// reports/roa_json writes it as roa.json (schema vff.roa/1), reports/roa_report renders it.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "proof/estimator_proof.hpp"
#include "closed_loop/model.hpp"
#include "roa/estimator.hpp"
#include "roa/geometry.hpp"
#include "roa/sweep.hpp"

namespace vff::roa {

/// One sample inside the certified set that breaks a claim of the certificate.
struct Violation {
  std::int64_t index = 0;
  std::vector<double> x;  ///< axis values
  std::string what;       ///< one line: which claim failed, by how much, along which run
};

/// The soundness check of the certificate on a sweep's samples.
struct Soundness {
  double c = 0;                       ///< the level checked
  std::int64_t inside = 0;            ///< samples with E(g_ee(0)) < c
  std::int64_t reached_horizon = 0;   ///< of those, loop (B) runs that reached the horizon
  std::int64_t arm_failures = 0;      ///< of those, loop (B) runs that ended in a failure
  std::map<std::string, std::int64_t> inside_labels;  ///< label counts of the inside samples
  std::vector<Violation> violations;
  bool sound() const { return violations.empty(); }
  std::string verdict() const;        ///< one line: sound, or how many samples violate
};

/// Checks the certificate's claims (MODEL.md §9) on the samples of a sweep for the level c.
/// The certificate claims, for every start with E(g_ee(0)) < c: E(g_ee(t)) is
/// non-increasing, |ê_R(t)| ≤ 1, and the estimate converges. A sample inside violates it if,
/// along loop (B) or along the estimator-only run from the same g_ee(0), E(g_ee) rises
/// between two output rows by more than rise_tolerance(E(g_ee(0))), max |ê_R| exceeds
/// 1 (+1e-12), or the run reached the horizon with |e_e(T)| above tol. A loop (B) run that
/// ends early in an arm failure is not a violation (the certificate does not speak of the
/// arm); such samples are counted.
/// \param samples rows of a LoopRunner (loop_extra_columns())
/// \param c       level of the certified set
/// \param horizon the runs' t_end [s]
/// \param tol     convergence tolerance on |e_e(T)|
Soundness check_soundness(const std::vector<Sample>& samples, double c, double horizon, double tol);

/// The certified set {E(g_ee(0)) < c} on a grid `refine` times finer than the sweep's (at
/// most 401 per axis). \return its region (2-D: rings for drawing) and measure
RegionSummary certified_region(const Model& base, const std::vector<Axis>& axes, double c, int refine = 4);

/// Throughput of the run that computed a sweep (absent after a merge).
struct Throughput {
  int threads = 0;  ///< rank 0's under MPI
  int ranks = 1;    ///< MPI ranks (1 without MPI)
  std::int64_t computed = 0, resumed = 0;
  double wall_time_s = 0, runner_time_s = 0;  ///< [s]
  double samples_per_s = 0;                   ///< computed / wall time
  int hardware_threads = 0;
};
/// The throughput record of a finished run_sweep.
Throughput throughput_of(const SweepResult& r);

/// The regions of a sweep, each as geometry on the sweep's cells.
struct SweepRegions {
  RegionSummary converged;            ///< label converged
  RegionSummary converged_any;        ///< converged or converged_outside_domain
  RegionSummary estimator_converged;  ///< the estimator alone converges (est_converged)
  RegionSummary certified_samples;    ///< E(g_ee(0)) < c* on the sweep's samples
  RegionSummary certified;            ///< E(g_ee(0)) < c* on a 4× finer grid
  /// E(g_ee(0)) < c_lo, the proven level (when the sweep proved one, c_lo > 0), on the same
  /// finer grid: where on the slice the proof's claim holds, drawn by the report.
  std::optional<RegionSummary> proven;
};

/// Certified measure / measure of the starts from which the estimator alone converges.
struct Conservativeness {
  double ratio = std::numeric_limits<double>::quiet_NaN();  ///< NaN if nothing converges
  double certified_measure = 0, estimator_converged_measure = 0, certified_fine_measure = 0;
  std::int64_t certified_samples = 0;
  std::int64_t certified_and_estimator_converged = 0;
};

/// The level of the certified set a sweep is summarised with.
struct CertifiedLevel {
  double c = 0;
  std::string source;                    ///< "estimate_c_star" or "--c-star"
  std::optional<EstimatorRoa> estimate;  ///< the estimate, when it was estimated
  std::optional<proof::ProofResult> proven;  ///< the proven lower level below it (when estimated and asked)
};

/// What a finished sweep says (one scenario variant).
struct SweepSummary {
  std::string scenario, source;
  std::string variant;                   ///< "" for the scenario as given, else KEY=VALUE
  std::vector<Axis> axes;
  double horizon_s = 0, convergence_tol = 0, output_dt_s = 0;
  bool project_in_free_flight = true;
  std::vector<Sample> samples;           ///< sorted by index, the whole grid
  std::map<std::string, std::int64_t> labels;
  CertifiedLevel level;
  double c_analytic = 1.0;               ///< (11): E(g_ee) < 1 ⇒ |θ_ee| < π/2
  SweepRegions regions;
  Conservativeness conservativeness;
  std::map<std::string, std::int64_t> certified_labels;  ///< loop (B) labels inside the certified set
  Soundness soundness;
  std::optional<Throughput> throughput;
};

struct SweepSummaryInputs {
  const Model* base = nullptr;
  std::vector<Axis> axes;
  std::vector<Sample> samples;      ///< sorted by index, the whole grid
  CertifiedLevel level;
  double tol = 0;                   ///< convergence tolerance
  double output_dt = 0;             ///< [s]
  std::string variant;              ///< "" for the scenario as given, else KEY=VALUE
  std::optional<Throughput> throughput;
};

/// Summarises one finished sweep: labels, regions, the certified set, soundness.
/// \pre in.base not null; in.samples cover the grid of in.axes
SweepSummary summarise_sweep(const SweepSummaryInputs& in);

/// Per variant: samples converged in the main sweep only, in the variant only, in both,
/// and the two converged measures.
struct SweepComparison {
  std::string variant;
  std::int64_t both = 0, main_only = 0, variant_only = 0;
  double main_area = 0, variant_area = 0;  ///< converged measures (axis units)
};
std::vector<SweepComparison> compare_sweeps(const SweepSummary& main, const std::vector<SweepSummary>& variants);

}  // namespace vff::roa
