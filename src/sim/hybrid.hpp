// Hybrid (mode-switching) integration with SUNDIALS CVODES (MODEL.md §7).
//
// A HybridSystem supplies a right-hand side per mode, a fixed set of root functions
// (inactive ones return a constant), and what happens at a root (state reset, new mode,
// labelled events). The Integrator owns the CVODES memory and reuses it across runs of
// systems of the same size and method — sweeps run thousands of simulations — by
// CVodeReInit/CVodeQuadReInit instead of re-creating it.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/event.hpp"

namespace vff {

/// A discrete clock's state: counters that change only at clock times (LoopB: the camera
/// frame delivered, the target path's segment now and in the delayed image).
using ClockState = std::array<long, 3>;

class HybridSystem {
 public:
  virtual ~HybridSystem() = default;
  virtual int size() const = 0;
  virtual int num_roots() const { return 0; }
  /// Per root: −1 only downward crossings, +1 only upward, 0 both.
  virtual void root_directions(int* dir) const {
    for (int i = 0; i < num_roots(); ++i) dir[i] = 0;
  }
  virtual int num_quadratures() const { return 0; }
  /// ẋ = f(t, x; mode). Returns false if f cannot be evaluated (reason in failure()).
  virtual bool rhs(double t, const double* x, int mode, double* xdot) = 0;
  virtual bool quadrature_rhs(double, const double*, int, double*) { return true; }
  virtual void roots(double, const double*, int, double*) {}
  /// Called at a root: may reset x and mode and append events; returns true to stop the run.
  virtual bool on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) = 0;
  /// The conditions that the root functions watch, checked at a state the run starts from:
  /// at t0 (at_start) and after every jump. A root fires only on a crossing, so a condition
  /// violated already there would otherwise go unreported. Appends an event per violated
  /// condition; returns true to stop the run (a terminal one is violated).
  virtual bool check_state(double, const double*, int, bool /*at_start*/, std::vector<Event>&) { return false; }
  /// Typical magnitude of each state component (for the difference-quotient Jacobian's
  /// increments); false leaves CVODES's own difference quotients in charge.
  virtual bool state_scales(double*) const { return false; }
  /// Projection onto the state manifold (e.g. unit quaternions) before every (re)start.
  virtual void project(double*) {}
  // A discrete clock (optional): a state that changes only at times fixed in advance (a
  // sampled camera's frame index, MODEL.md §4), not found by root finding. The integrator
  // stops at each clock time exactly (a CVODES stop time), records the rows on both sides
  // where the right-hand side changed and restarts there; the state x does not jump.
  /// The next clock time > t, or +∞ (no clock).
  virtual double next_clock_time(double) const { return kNoClock; }
  /// Advance the clock at its time t (x, mode: the state there). True if the right-hand side
  /// changed (the integrator restarts); false if nothing did (it goes on without a restart).
  virtual bool advance_clock(double, const double*, int) { return false; }
  /// The clock's state (recorded per output row; diagnostics at a stored row restore it).
  virtual ClockState clock_state() const { return {}; }
  virtual void set_clock_state(const ClockState&) {}
  /// The clock's state at the start of a run at t0 (called before anything else).
  virtual void start_clock(double) {}
  static constexpr double kNoClock = 1e300;
  // Forward sensitivities (optional; MODEL.md §10, DEPENDENCIES.md pitfall 6). Ns
  // parameters p_k of the system's own choosing; s_k = ∂x/∂p_k.
  virtual int num_sensitivities() const { return 0; }
  /// ṡ_k = f_x s_k + ∂f/∂p_k for every k (S[k], Sdot[k]: size() each), exact.
  virtual bool sens_rhs(double, const double*, int, const double* const*, double* const*) { return false; }
  /// At a root that on_roots() handled (x_minus, mode_minus before it; mode_plus after):
  /// for k < Ns, Rd[k] = R_x s_k + R_p,k and gd[k] = g_x s_k + g_p,k, and for k = Ns,
  /// Rd[Ns] = R_x f⁻ and gd[Ns] = g_x f⁻, where R is the state reset (the identity if the
  /// root only switches the mode) and g the root function that caused it. Returns false if
  /// the root changed neither the state nor the mode (sensitivities pass unchanged).
  virtual bool event_derivatives(double, const double*, int, int, const int*, const double* const*, const double*,
                                 double* const*, double*) {
    return false;
  }
  /// Label and detail of the last failed rhs() evaluation.
  virtual EventKind failure_kind() const { return EventKind::rhs_failure; }
  virtual std::string failure_detail() const { return ""; }

 protected:
  /// check_state() by on_roots(): every root function i with watch(i) and g_i < 0 at (t, x)
  /// is passed to on_roots() as a downward crossing (on a copy of x: nothing is reset).
  template <class Watch> bool report_violated(double t, const double* x, int mode, std::vector<Event>& events, Watch watch) {
    const int nr = num_roots();
    std::vector<double> g(static_cast<size_t>(nr));
    roots(t, x, mode, g.data());
    std::vector<int> found(static_cast<size_t>(nr), 0);
    bool any = false;
    for (int i = 0; i < nr; ++i)
      if (watch(i) && g[i] < 0) {
        found[i] = -1;
        any = true;
      }
    if (!any) return false;
    std::vector<double> xs(x, x + size());
    int m = mode;
    return on_roots(t, xs.data(), m, found.data(), events);
  }
};

/// Default integration tolerances of every run (a scenario's `simulation` and `tuning`
/// sections, the integrator's own options) and the bound on rtol that the scenario loader
/// and the command line check: rtol ∈ (0, kMaxRtol].
inline constexpr double kDefaultRtol = 1e-8;
inline constexpr double kDefaultAtol = 1e-10;
inline constexpr double kMaxRtol = 1e-2;
inline constexpr double kDefaultOutputDt = 1e-3;   ///< [s]
inline constexpr long kDefaultMaxSteps = 2000000;

struct IntegratorOptions {
  double t0 = 0, t_end = 1;
  double output_dt = kDefaultOutputDt;  ///< output grid spacing; every event time is added
  double rtol = kDefaultRtol, atol = kDefaultAtol;
  bool adams = false;        ///< CV_ADAMS instead of CV_BDF (Newton + dense direct solver both)
  /// More steps than this in one run is a "too_many_steps" failure. Independently, a run
  /// whose time advances less than 500 · 1e-10 · max(min(1 s, t_end − t0), |t|) over 500
  /// steps fails as "integration_stalled" (steps shrinking at a singularity of the vector field).
  long max_steps = kDefaultMaxSteps;
  int max_events = 100;      ///< more events (or kMarksPerEvent × as many marks) than this is a "zeno" failure
  bool record = true;        ///< store the output grid (false: only the final state)
  /// Carry the system's forward sensitivities (CVODES staggered corrector, error control on
  /// them, saltation jump at every event). s(t0) = 0 unless sens0 (Ns × size()) is given.
  bool sensitivities = false;
  std::vector<double> sens0;
  std::vector<double> sens_scale;  ///< |p_k| for the sensitivity tolerances (default 1)
  bool saltation = true;           ///< false only to show that the jump is needed (tests)
  /// Only the first this many components of each sensitivity enter the error test (−1:
  /// all). Integrals appended to a state (costs) need not: nothing feeds back from them,
  /// so their sensitivities are as accurate as the steps the others ask for make them.
  int sens_error_components = -1;
};

/// Integrator counters summed over all segments of a run (CVODES resets them on ReInit).
struct IntegratorStats {
  long steps = 0, rhs_evals = 0, rhs_evals_jac = 0, jac_evals = 0, lin_setups = 0;
  long root_evals = 0, err_test_fails = 0, nonlin_iters = 0, nonlin_conv_fails = 0;
  int restarts = 0;
  long clock_ticks = 0;     ///< clock times passed (camera frames delivered)
  long clock_restarts = 0;  ///< of them, where the right-hand side changed (a restart)
  double wall_time = 0;  ///< [s]
};

/// States on the output grid (plus event times, where the pre- and post-jump rows both appear).
struct Trajectory {
  int nx = 0, nq = 0;
  std::vector<double> t;
  std::vector<int> mode;
  std::vector<ClockState> clock;  ///< the system's clock state per row (HybridSystem::clock_state)
  std::vector<double> x;  ///< row-major, t.size() × nx
  std::vector<double> Q;  ///< quadratures, t.size() × nq
  size_t rows() const { return t.size(); }
  const double* state(size_t i) const { return x.data() + i * nx; }
  const double* quad(size_t i) const { return Q.data() + i * nq; }
};

enum class RunOutcome { finished, failed };

struct RunResult {
  Trajectory traj;
  std::vector<Event> events;
  RunOutcome outcome = RunOutcome::finished;
  std::optional<EventKind> failure;  ///< kind of the terminal event, if any
  double t_final = 0;
  std::vector<double> x_final;
  int mode_final = 0;
  ClockState clock_final{};
  IntegratorStats stats;
  std::vector<double> sens_final;               ///< Ns × size(), row k = ∂x(t_final)/∂p_k
  std::vector<std::vector<double>> event_dtau;  ///< per event with a jump: dτ/dp_k (Ns)
  long sens_rhs_evals = 0;                      ///< sensitivity right-hand-side calls
};

/// "finished", or "failed:<kind>" with the terminal event's name.
inline std::string outcome_label(const RunResult& r) {
  if (r.outcome == RunOutcome::finished) return "finished";
  return std::string("failed:") + (r.failure ? event_name(*r.failure) : "unknown");
}

/// Owns one CVODES instance; not thread-safe (use one per thread).
class Integrator {
 public:
  Integrator();
  ~Integrator();
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  RunResult run(HybridSystem& sys, const std::vector<double>& x0, int mode0, const IntegratorOptions& opt);

  /// Number of times the CVODES memory was created (1 after many runs of one size: reuse works).
  int creations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vff
