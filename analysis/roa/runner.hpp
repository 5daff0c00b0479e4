// The loop-(B) sample runner of `vff roa sweep` (MODEL.md §9): one closed-loop run per
// sample of the grid, labelled
//   converged                 in contact at T with |e_c|, |e_e|, |λ − λ_d| ≤ tol, and |ê_R| ≤ 1
//                             along the whole run (the (11) domain never left)
//   converged_outside_domain  converged, but the small-angle domain |ê_R| ≤ 1 was left
//   not_converged             finished the horizon without converging (reason says why)
//   failed:<kind>             ended in a failure event (kinematic_singularity,
//                             feature_behind_camera, estimate_diverged,
//                             small_angle_rebuild_singular, too_many_steps, zeno,
//                             integrator_failure, …) or could not start (ik_unreachable)
// tol is the scenario's certificate.convergence_tol (the certificate's check 5 uses it too).
//
// Besides the label, each sample records what the soundness check of the estimator
// certificate needs (E(g_ee(t)) along the run, max |ê_R|, whether the run reached the
// horizon) and, because with a static target the estimator is autonomous, the outcome of
// the estimator-only dynamics from the same g_ee(0) over the same horizon: whether the
// estimator alone converges, whatever the arm does.
#pragma once

#include <limits>
#include <memory>
#include <vector>

#include "certificate/options.hpp"
#include "closed_loop/model.hpp"
#include "roa/sweep.hpp"
#include "sim/hybrid.hpp"

namespace vff::roa {

struct LoopSweepOptions {
  double output_dt = 0.01;  ///< [s] grid on which E(g_ee(t)), |ê_R(t)| and the errors are sampled
  /// Convergence tolerance (> 0): the scenario's certificate.convergence_tol (Study::cert).
  double convergence_tol = CertificateOptions{}.convergence_tol;
  bool estimator_run = true;  ///< also integrate the estimator alone (the estimator_* columns)
  /// Integrator steps per run (at most the scenario's simulation.max_steps). Converging runs of
  /// the paper scenario take 1100–2500; a run that grinds on (e.g. at the edge |ê_R| = 1 of the
  /// (11) domain, where q̈_r is unbounded) ends as failed:too_many_steps instead of stalling
  /// the sweep.
  long max_steps = 20000;
};

/// The extra columns of samples.csv a LoopRunner fills:
///   t_final_s        end of the run [s] (< horizon when it failed)
///   t_impact_s       first impact [s] (NaN if none)
///   E_ee_T           E(g_ee) at the end of the run
///   E_ee_rise        max over consecutive output rows of E(g_ee(t_k+1)) − E(g_ee(t_k)) (≤ 0: never rose)
///   norm_e_c_T, norm_e_e_T, lambda_err_T   errors at the end of the run
///   domain_left      1 if the run left |ê_R| ≤ 1, else 0
///   steps            integrator steps
///   est_E_T, est_E_rise, est_max_eR        the same for the estimator-only run
///   est_converged    1 if the estimator alone ends with |e_e(T)| ≤ tol, never left |ê_R| ≤ 1
///                    and never raised E by more than rise_tolerance(E_ee(0)); else 0 (NaN without the estimator run)
std::vector<std::string> loop_extra_columns();

/// How much E(g_ee) may rise between two output rows before it counts as rising: the
/// integration error of E at the default tolerances (rtol 1e-8) is far below it, a
/// violated D > 0 far above it.
double rise_tolerance(double E0);

/// Runs loop (B) for samples of a sweep over `axes` of the scenario `base`, with one pair of
/// reused CVODES integrators per thread id. The result depends only on the axis values.
class LoopRunner {
 public:
  /// Throws std::invalid_argument (one line) if an axis names no parameter of the scenario.
  LoopRunner(const Model& base, std::vector<Axis> axes, LoopSweepOptions opt, int threads);
  ~LoopRunner();
  SampleResult run(const std::vector<double>& values, int thread_id);
  /// A SampleRunner that calls run().
  SampleRunner runner();
  /// The scenario with the axis values of a sample applied (what run() simulates).
  Model sample_model(const std::vector<double>& values, std::string* failure = nullptr) const;
  double tolerance() const { return tol_; }

 private:
  struct Workspace;
  Model base_;
  std::vector<Axis> axes_;
  LoopSweepOptions opt_;
  double tol_;
  std::vector<std::unique_ptr<Workspace>> ws_;
};

}  // namespace vff::roa
