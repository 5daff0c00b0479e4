// What a finished sweep says (MODEL.md §9): label counts, the converged regions as geometry,
// the certified estimator set {E(g_ee(0)) < c*} in the same slice, the soundness check of
// what that certificate claims, and the conservativeness ratio. Everything goes into the
// roa.json document (schema vff.roa/1) that reports/roa_report renders.
//
// Soundness. The certificate (MODEL.md §9) claims for every start with E(g_ee(0)) < c*:
// E(g_ee(t)) is non-increasing, |ê_R(t)| ≤ 1, and the estimate converges. A sample inside
// the set violates it if, along the closed loop (B) or along the estimator-only run from
// the same g_ee(0) (the estimator is autonomous for a static target):
//   * E(g_ee) rises between two output rows by more than rise_tolerance(E(g_ee(0))),
//   * max |ê_R| exceeds 1 (+1e-12),
//   * the run reached the horizon and |e_e(T)| is above the convergence tolerance.
// A loop (B) run that ends early in an arm failure (singularity, …) is not a violation: the
// estimator certificate does not speak of the arm; such samples are counted and listed.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "closed_loop/model.hpp"
#include "roa/geometry.hpp"
#include "roa/sweep.hpp"

namespace vff::roa {

struct Violation {
  std::int64_t index = 0;
  std::vector<double> x;  ///< axis values
  std::string what;       ///< one line: which claim failed, by how much, along which run
};

struct Soundness {
  double c = 0;                       ///< the level checked
  std::int64_t inside = 0;            ///< samples with E(g_ee(0)) < c
  std::int64_t reached_horizon = 0;   ///< of those, loop (B) runs that reached the horizon
  std::int64_t arm_failures = 0;      ///< of those, loop (B) runs that ended in a failure
  std::map<std::string, std::int64_t> inside_labels;  ///< label counts of the inside samples
  std::vector<Violation> violations;
  bool sound() const { return violations.empty(); }
  nlohmann::json to_json(const std::vector<Axis>& axes) const;
};

/// Checks the certificate's claims on the samples of a sweep (rows of a LoopRunner:
/// loop_extra_columns()) for the level c. horizon: the runs' t_end [s]; tol: the
/// convergence tolerance.
Soundness check_soundness(const std::vector<Sample>& samples, double c, double horizon, double tol);

/// The certified set {E(g_ee(0)) < c} on a grid `refine` times finer than the sweep's (at
/// most 401 per axis): its region (2-D: rings for drawing) and measure.
RegionSummary certified_region(const Model& base, const std::vector<Axis>& axes, double c, int refine = 4);

struct SweepSummaryInputs {
  const Model* base = nullptr;
  std::vector<Axis> axes;
  std::vector<Sample> samples;      ///< sorted by index, the whole grid
  double c_star = 0;                ///< level of the certified set
  std::string c_source;             ///< "estimate_c_star" or "--c-star"
  nlohmann::json estimator;         ///< the estimator document (to_json(EstimatorRoa)) or null
  double tol = 0;                   ///< convergence tolerance
  double output_dt = 0;
  std::string variant;              ///< "" for the scenario as given, else KEY=VALUE
  nlohmann::json throughput;        ///< threads, wall time, samples/s (null after a merge)
};

/// The roa.json document of one sweep (schema vff.roa/1; see reports/README.md).
nlohmann::json sweep_summary(const SweepSummaryInputs& in);

}  // namespace vff::roa
