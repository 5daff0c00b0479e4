#include "sim/hybrid.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "sim/integrator_impl.hpp"
#include "sim/saltation.hpp"

namespace vff {

namespace {

/// One Integrator::run, split into its steps. Impl is Integrator::Impl (a template
/// parameter, so that this helper need not name the private type).
template <class Impl> class RunLoop {
 public:
  RunLoop(Impl& m, HybridSystem& sys, const IntegratorOptions& o, const std::vector<double>& x0, int mode0)
      : m_(m), sys_(sys), o_(o), nx_(sys.size()), nq_(sys.num_quadratures()), x_(x0), qv_(nq_, 0.0),
        q_offset_(nq_, 0.0), t_(o.t0) {
    sys_.project(x_.data());
    res_.traj.nx = nx_;
    res_.traj.nq = nq_;
    m_.mode = mode0;
    m_.last_error.clear();
    ns_ = o.sensitivities ? sys.num_sensitivities() : 0;
    if (o.sensitivities && ns_ <= 0) throw std::invalid_argument("Integrator::run: the system carries no sensitivities");
    S_.assign(static_cast<size_t>(ns_) * nx_, 0.0);
    if (ns_ > 0 && !o.sens0.empty()) {
      if (o.sens0.size() != S_.size()) throw std::invalid_argument("Integrator::run: sens0 must hold Ns × size() values");
      S_ = o.sens0;
    }
    m_.sens_calls = 0;
    sys_.start_clock(o_.t0);
    m_.start(sys_, o_, o_.t0, x_.data(), ns_, S_.data());
    set_stop();
    record(o_.t0, x_.data(), mode0);
    const double grid = std::ceil((o_.t_end - o_.t0) / o_.output_dt - 1e-9);
    if (!(o_.output_dt > 0) || !(grid <= kMaxGrid))
      throw std::invalid_argument("Integrator::run: an output grid of (t_end - t0)/output_dt = " + std::to_string(grid) +
                                  " points (more than 1e9, or output_dt <= 0)");
    n_grid_ = std::max<long>(1, static_cast<long>(grid));
    // The grid's rows (and a few events) in one allocation: growing the vectors row by row
    // copied them again and again (10 % of the paper scenario's 3-s run with 3,001 rows).
    // A grid longer than kMaxReservedRows grows as before (a run may end long before t_end).
    if (o_.record) {
      const size_t rows = std::min<size_t>(static_cast<size_t>(n_grid_) + 1 + kReservedEventRows, kMaxReservedRows);
      Trajectory& tr = res_.traj;
      tr.t.reserve(rows);
      tr.mode.reserve(rows);
      tr.clock.reserve(rows);
      tr.x.reserve(rows * static_cast<size_t>(nx_));
      tr.Q.reserve(rows * static_cast<size_t>(nq_));
    }
    ytmp_ = N_VClone(m_.y);
    qtmp_ = nq_ > 0 ? N_VClone(m_.yQ) : nullptr;
    t_hist_.assign(kStallWindow, -std::numeric_limits<double>::infinity());
    stall_scale_ = std::min(1.0, std::abs(o_.t_end - o_.t0));
  }
  ~RunLoop() {
    N_VDestroy(ytmp_);
    if (qtmp_) N_VDestroy(qtmp_);
  }
  RunLoop(const RunLoop&) = delete;
  RunLoop& operator=(const RunLoop&) = delete;

  /// One step at a time; the output grid is filled by CVODES's interpolant (CVodeGetDky), so
  /// that an output point costs neither a step nor a root-function evaluation.
  RunResult run() {
    if (start_invalid(N_VGetArrayPointer(m_.y), m_.mode, true)) return finish();
    bool done = false;
    while (!done) {
      if (!guard_step()) break;
      // In CV_ONE_STEP mode CVODES reads tout only after a (re)start, for the direction and
      // its initial-step heuristic, whose lower bound is 100 ε |tout|: a horizon of 1e100 s
      // would make the first step 1e86 s. The heuristic sees at most kStepHorizon ahead.
      const double tout = std::min(o_.t_end, t_ + kStepHorizon);
      const int flag = CVode(m_.mem, tout, m_.y, &t_, CV_ONE_STEP);
      if (flag < 0) {
        step_failed(flag);
        break;
      }
      if (!fill_grid()) break;
      double* y = N_VGetArrayPointer(m_.y);
      if (nq_ > 0) {
        sunrealtype tq;
        CVodeGetQuad(m_.mem, &tq, m_.yQ);  // at t (the root time on a root return)
        std::copy(N_VGetArrayPointer(m_.yQ), N_VGetArrayPointer(m_.yQ) + nq_, qv_.begin());
      }
      if (flag == CV_ROOT_RETURN) {
        if (!handle_roots(y)) break;
        continue;
      }
      if (flag == CV_TSTOP_RETURN && t_ < o_.t_end) {  // a clock time, not the horizon
        if (!handle_clock(y)) break;
        continue;
      }
      done = flag == CV_TSTOP_RETURN || t_ >= o_.t_end;
    }
    return finish();
  }

 private:
  static constexpr long kStallWindow = 500;  ///< steps over which the time must advance
  static constexpr double kStepHorizon = 1e6;  ///< [s] see run()
  static constexpr double kMaxGrid = 1e9;      ///< output grid points of one run, at most
  static constexpr size_t kReservedEventRows = 16;       ///< rows reserved beyond the grid (events)
  static constexpr size_t kMaxReservedRows = 1u << 17;    ///< rows reserved at most (131,072)

  /// HybridSystem::check_state at a (re)start; true if a violated condition ends the run.
  bool start_invalid(const double* y, int mode, bool at_start) {
    if (!sys_.check_state(t_, y, mode, at_start, res_.events)) return false;
    fail_by_terminal_event();
    return true;
  }
  /// The run has failed by the system's own terminal event: the first one is its failure.
  void fail_by_terminal_event() {
    res_.outcome = RunOutcome::failed;
    for (const auto& ev : res_.events)
      if (ev.terminal) {
        res_.failure = ev.kind;
        break;
      }
  }

  void record(double t, const double* xs, int mode) {
    if (!o_.record) return;
    Trajectory& tr = res_.traj;
    tr.t.push_back(t);
    tr.mode.push_back(mode);
    tr.clock.push_back(sys_.clock_state());
    tr.x.insert(tr.x.end(), xs, xs + nx_);
    for (int i = 0; i < nq_; ++i) tr.Q.push_back(q_offset_[i] + qv_[i]);
  }
  double grid_time(long k) const { return k >= n_grid_ ? o_.t_end : o_.t0 + static_cast<double>(k) * o_.output_dt; }
  /// A terminal failure event of kind `kind` at tf; the run's outcome becomes failed.
  Event* fail(double tf, EventKind kind) {
    Event ev;
    ev.t = tf;
    ev.kind = kind;
    ev.terminal = true;
    ev.mode_before = ev.mode_after = m_.mode;
    res_.events.push_back(ev);
    res_.outcome = RunOutcome::failed;
    res_.failure = kind;
    return &res_.events.back();
  }
  /// The step budget and the stall detection (CV_ONE_STEP: CVodeSetMaxNumSteps bounds one
  /// call, this the run). False: the run has failed.
  bool guard_step() {
    if (++steps_taken_ > o_.max_steps) {
      Event* ev = fail(t_, EventKind::too_many_steps);
      ev->data.set("max_steps", o_.max_steps);
      return false;
    }
    double& t_then = t_hist_[static_cast<size_t>(steps_taken_ % kStallWindow)];
    // Stalled: kStallWindow steps advanced time by less than 1e-10 of its own scale each, the
    // scale being |t| (where round-off puts a floor under the steps) but at least the
    // horizon's, up to 1 s: it does not grow with t_end, or a long horizon would call the
    // ordinary small steps of an impact a stall.
    if (t_ - t_then < kStallWindow * 1e-10 * std::max(stall_scale_, std::abs(t_))) {
      Event* ev = fail(t_, EventKind::integration_stalled);
      ev->data.set("window_steps", kStallWindow);
      ev->data.set("advance_s", t_ - t_then);
      return false;
    }
    t_then = t_;
    return true;
  }
  /// A failed CVode call: the system's own failure label, or CVODES's flag.
  void step_failed(int flag) {
    sunrealtype tc = t_;
    CVodeGetCurrentTime(m_.mem, &tc);
    t_ = tc;
    if (flag == CV_RHSFUNC_FAIL || flag == CV_REPTD_RHSFUNC_ERR || flag == CV_UNREC_RHSFUNC_ERR) {
      fail(tc, sys_.failure_kind())->data.set("detail", sys_.failure_detail());
    } else {
      Event* ev = fail(tc, EventKind::integrator_failure);
      char* flag_name = CVodeGetReturnFlagName(flag);  // malloc'ed by CVODES: ours to free
      ev->data.set("flag", flag_name ? flag_name : "unknown");
      std::free(flag_name);
      ev->data.set("detail", m_.last_error);
    }
  }
  /// The grid points passed by this step (up to the root time on a root return). False: a
  /// non-finite state was interpolated (the run has failed).
  bool fill_grid() {
    while (k_ <= n_grid_ && grid_time(k_) <= t_) {
      const double tk = grid_time(k_);
      CVodeGetDky(m_.mem, tk, 0, ytmp_);
      if (nq_ > 0) {
        CVodeGetQuadDky(m_.mem, tk, 0, qtmp_);
        std::copy(N_VGetArrayPointer(qtmp_), N_VGetArrayPointer(qtmp_) + nq_, qv_.begin());
      }
      const double* yk = N_VGetArrayPointer(ytmp_);
      if (!std::all_of(yk, yk + nx_, [](double v) { return std::isfinite(v); })) {
        fail(tk, EventKind::non_finite_state);
        return false;
      }
      record(tk, yk, m_.mode);
      ++k_;
    }
    return true;
  }
  /// CVODES's sensitivities at t_ into S_.
  void read_sensitivities() {
    sunrealtype ts;
    CVodeGetSens(m_.mem, &ts, m_.yS);
    for (int kk = 0; kk < ns_; ++kk)
      std::copy(N_VGetArrayPointer(m_.yS[kk]), N_VGetArrayPointer(m_.yS[kk]) + nx_, S_.begin() + kk * nx_);
  }
  /// x⁻, f⁻ and the sensitivities just before the event at t_ (for the saltation jump).
  void capture_before_event(const double* y, std::vector<double>& x_minus, std::vector<double>& f_minus) {
    x_minus.assign(y, y + nx_);
    f_minus.resize(nx_);
    read_sensitivities();
    if (!sys_.rhs(t_, x_minus.data(), m_.mode, f_minus.data()))
      throw std::runtime_error("Integrator::run: right-hand side failed at an event it had just passed");
  }
  /// A root return: the system's reset and events, the Zeno bound, the restart. False: the
  /// run ends here. From a clock time (handle_clock): `clock_found` are the root functions
  /// that the clock's change took across zero, the row before it is recorded already, and
  /// the run restarts even where the roots change nothing (the right-hand side did).
  bool handle_roots(double* y, const std::vector<int>* clock_found = nullptr) {
    const bool at_clock = clock_found != nullptr;
    if (!at_clock) record(t_, y, m_.mode);
    std::vector<int> found(sys_.num_roots());
    if (at_clock) found = *clock_found;
    else CVodeGetRootInfo(m_.mem, found.data());
    const size_t before = res_.events.size();
    int mode = m_.mode;
    const std::vector<double> y_before(y, y + nx_);
    const int mode_minus = m_.mode;
    std::vector<double> x_minus, f_minus;
    if (ns_ > 0 && !at_clock) capture_before_event(y, x_minus, f_minus);
    bool terminal = sys_.on_roots(t_, y, mode, found.data(), res_.events);
    for (size_t k = before; k < res_.events.size(); ++k) ++(is_mark(res_.events[k].kind) ? n_marks_ : n_events_);
    if (!terminal && (n_events_ > o_.max_events || n_marks_ > kMarksPerEvent * o_.max_events)) {
      Event* ev = fail(t_, EventKind::zeno);
      ev->mode_before = ev->mode_after = mode;
      ev->data.set("events", n_events_);
      ev->data.set("marks", n_marks_);
      ev->data.set("max_events", o_.max_events);
      terminal = true;
    }
    // An event that changes neither the state nor the mode (e.g. the small-angle domain
    // left) needs no restart: CVODES goes on from its own state past the root. A restart
    // there would start on the root's zero, where round-off can report it again and again.
    if (!at_clock && !terminal && mode == m_.mode && std::equal(y_before.begin(), y_before.end(), y)) return true;
    m_.mode = mode;
    sys_.project(y);
    record(t_, y, m_.mode);
    // At a clock time the event's time is fixed (it does not move with the parameters) and a
    // mode switch there leaves x continuous: the sensitivities pass unchanged.
    if (ns_ > 0 && !terminal && !at_clock)
      apply_saltation(sys_, o_, t_, x_minus, mode_minus, found.data(), f_minus, y, mode, S_, res_);
    if (terminal) {
      fail_by_terminal_event();
      return false;
    }
    ++res_.stats.restarts;
    restart(y);
    return !start_invalid(N_VGetArrayPointer(m_.y), m_.mode, false);
  }
  /// CVODES from (t_, y) again: counters summed, quadratures carried, the next stop set.
  void restart(const double* y) {
    m_.accumulate(res_.stats);
    for (int i = 0; i < nq_; ++i) q_offset_[i] += qv_[i];
    std::fill(qv_.begin(), qv_.end(), 0.0);
    m_.start(sys_, o_, t_, y, ns_, S_.data());
    set_stop();
  }
  /// The horizon or the next clock time, whichever comes first, as CVODES's stop time.
  void set_stop() {
    const double tc = sys_.next_clock_time(t_);
    if (tc < o_.t_end) CVodeSetStopTime(m_.mem, tc);
    else CVodeSetStopTime(m_.mem, o_.t_end);
  }
  /// A clock time (a stop time before the horizon): advance the system's clock; where the
  /// right-hand side changed, the rows on both sides, the root functions that the change
  /// took across zero (handled as found there, with the system's events), the restart.
  /// False: the run ends here.
  bool handle_clock(double* y) {
    ++res_.stats.clock_ticks;
    const int nr = sys_.num_roots();
    std::vector<double> g0(static_cast<size_t>(nr)), g1(static_cast<size_t>(nr));
    if (nr > 0) sys_.roots(t_, y, m_.mode, g0.data());
    Trajectory& tr = res_.traj;
    // The row before the change (unless the grid put one at this very time already).
    const bool pre_row = o_.record && (tr.t.empty() || tr.t.back() != t_);
    if (pre_row) record(t_, y, m_.mode);
    if (!sys_.advance_clock(t_, y, m_.mode)) {
      if (pre_row) drop_last_row();
      set_stop();
      return true;
    }
    ++res_.stats.clock_restarts;
    std::vector<int> found(static_cast<size_t>(nr), 0), dir(static_cast<size_t>(nr), 0);
    bool any = false;
    if (nr > 0) {
      sys_.roots(t_, y, m_.mode, g1.data());
      sys_.root_directions(dir.data());
      for (int i = 0; i < nr; ++i) {
        const int s = g0[i] >= 0 && g1[i] < 0 ? -1 : g0[i] < 0 && g1[i] >= 0 ? 1 : 0;
        if (s != 0 && (dir[i] == 0 || dir[i] == s)) {
          found[i] = s;
          any = true;
        }
      }
    }
    if (ns_ > 0) read_sensitivities();  // continuous across the clock time
    if (any) return handle_roots(y, &found);
    sys_.project(y);
    record(t_, y, m_.mode);
    restart(y);
    return !start_invalid(N_VGetArrayPointer(m_.y), m_.mode, false);
  }
  void drop_last_row() {
    Trajectory& tr = res_.traj;
    tr.t.pop_back();
    tr.mode.pop_back();
    tr.clock.pop_back();
    tr.x.resize(tr.x.size() - static_cast<size_t>(nx_));
    tr.Q.resize(tr.Q.size() - static_cast<size_t>(nq_));
  }
  /// Final state, sensitivities and counters.
  RunResult finish() {
    m_.accumulate(res_.stats);
    for (int i = 0; i < nq_; ++i) q_offset_[i] += qv_[i];
    res_.t_final = t_;
    const double* y = N_VGetArrayPointer(m_.y);
    res_.x_final.assign(y, y + nx_);
    res_.mode_final = m_.mode;
    res_.clock_final = sys_.clock_state();
    if (ns_ > 0) {
      sunrealtype ts;
      if (CVodeGetSens(m_.mem, &ts, m_.yS) >= 0) {
        res_.sens_final.resize(static_cast<size_t>(ns_) * nx_);
        for (int kk = 0; kk < ns_; ++kk)
          std::copy(N_VGetArrayPointer(m_.yS[kk]), N_VGetArrayPointer(m_.yS[kk]) + nx_,
                    res_.sens_final.begin() + kk * nx_);
      }
      res_.sens_rhs_evals = m_.sens_calls;
    }
    return std::move(res_);
  }

  Impl& m_;
  HybridSystem& sys_;
  const IntegratorOptions& o_;
  const int nx_, nq_;
  int ns_ = 0;
  RunResult res_;
  std::vector<double> x_, S_, qv_, q_offset_;  ///< state, sensitivities, quadratures (this segment, before it)
  double t_;
  long n_grid_ = 1, k_ = 1, steps_taken_ = 0;
  int n_events_ = 0;  ///< events that reset the state or the mode (the Zeno bound max_events)
  int n_marks_ = 0;   ///< marks (is_mark): bounded by kMarksPerEvent · max_events
  N_Vector ytmp_ = nullptr, qtmp_ = nullptr;
  std::vector<double> t_hist_;  ///< the time reached kStallWindow steps ago (a ring buffer)
  double stall_scale_ = 1;  ///< [s] see guard_step()
};
}  // namespace

Integrator::Integrator() : impl_(std::make_unique<Impl>()) {}
Integrator::~Integrator() = default;
int Integrator::creations() const { return impl_->creations; }

RunResult Integrator::run(HybridSystem& sys, const std::vector<double>& x0, int mode0, const IntegratorOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunResult res = RunLoop<Impl>(*impl_, sys, o, x0, mode0).run();
  res.stats.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace vff
