#include "sim/hybrid.hpp"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace vff {

nlohmann::json IntegratorStats::to_json() const {
  return {{"steps", steps},
          {"rhs_evals", rhs_evals},
          {"rhs_evals_for_jacobian", rhs_evals_jac},
          {"jacobian_evals", jac_evals},
          {"linear_solver_setups", lin_setups},
          {"root_function_evals", root_evals},
          {"error_test_failures", err_test_fails},
          {"nonlinear_iterations", nonlin_iters},
          {"nonlinear_convergence_failures", nonlin_conv_fails},
          {"restarts", restarts},
          {"wall_time_s", wall_time}};
}

struct Integrator::Impl {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr, yQ = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  int n = -1, nroots = -1, nquad = -1;
  bool adams = false;
  int creations = 0;
  std::vector<double> scales;
  bool own_jacobian = false;
  long jac_rhs_evals = 0;
  // per run
  HybridSystem* sys = nullptr;
  int mode = 0;
  std::string last_error;

  Impl() {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw std::runtime_error("SUNContext_Create failed");
  }
  ~Impl() {
    release();
    if (ctx) SUNContext_Free(&ctx);
  }
  void release() {
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (yQ) N_VDestroy(yQ);
    mem = nullptr; LS = nullptr; A = nullptr; y = nullptr; yQ = nullptr;
  }

  static int f(sunrealtype t, N_Vector y, N_Vector ydot, void* ud) {
    auto* self = static_cast<Impl*>(ud);
    return self->sys->rhs(t, N_VGetArrayPointer(y), self->mode, N_VGetArrayPointer(ydot)) ? 0 : -1;
  }
  static int fQ(sunrealtype t, N_Vector y, N_Vector qdot, void* ud) {
    auto* self = static_cast<Impl*>(ud);
    return self->sys->quadrature_rhs(t, N_VGetArrayPointer(y), self->mode, N_VGetArrayPointer(qdot)) ? 0 : -1;
  }
  static int g(sunrealtype t, N_Vector y, sunrealtype* gout, void* ud) {
    auto* self = static_cast<Impl*>(ud);
    self->sys->roots(t, N_VGetArrayPointer(y), self->mode, gout);
    return 0;
  }
  /// Forward-difference Jacobian with increments h_j = √ε · max(|y_j|, scale_j).
  /// CVODES's built-in quotient uses √ε · max(|y_j|, rtol |y_j| + atol): once a velocity
  /// has decayed to the atol level its increment is ~1e-18 and the column is round-off,
  /// which on the paper scenario costs hundreds of Newton failures after convergence.
  static int jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void* ud, N_Vector tmp1, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(ud);
    const int n = self->n;
    double* yv = N_VGetArrayPointer(y);
    const double* f0 = N_VGetArrayPointer(fy);
    double* f1 = N_VGetArrayPointer(tmp1);
    const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
    for (int j = 0; j < n; ++j) {
      const double yj = yv[j];
      const double h = sqrt_eps * std::max(std::abs(yj), self->scales[j]);
      yv[j] = yj + h;
      const double hh = yv[j] - yj;  // the increment actually represented
      const bool ok = self->sys->rhs(t, yv, self->mode, f1);
      yv[j] = yj;
      if (!ok) return 1;  // recoverable: CVODES retries with a smaller step
      double* col = SUNDenseMatrix_Column(J, j);
      for (int i = 0; i < n; ++i) col[i] = (f1[i] - f0[i]) / hh;
    }
    self->jac_rhs_evals += n;
    return 0;
  }

  static void err_handler(int, const char*, const char* function, char* msg, void* ud) {
    static_cast<Impl*>(ud)->last_error = std::string(function) + ": " + msg;
  }

  void check(int flag, const char* what) {
    if (flag < 0) throw std::runtime_error(std::string("CVODES set-up failed in ") + what + ": " + last_error);
  }

  /// (Re)initialise for this system and start point: create only when sizes or method change.
  void start(HybridSystem& s, const IntegratorOptions& o, double t0, const double* x0) {
    sys = &s;
    const int nx = s.size(), nr = s.num_roots(), nq = s.num_quadratures();
    if (!mem || nx != n || nr != nroots || nq != nquad || o.adams != adams) {
      release();
      n = nx; nroots = nr; nquad = nq; adams = o.adams;
      y = N_VNew_Serial(n, ctx);
      std::copy(x0, x0 + n, N_VGetArrayPointer(y));
      mem = CVodeCreate(adams ? CV_ADAMS : CV_BDF, ctx);
      if (!mem) throw std::runtime_error("CVodeCreate failed");
      check(CVodeSetErrHandlerFn(mem, err_handler, this), "CVodeSetErrHandlerFn");
      check(CVodeInit(mem, f, t0, y), "CVodeInit");
      check(CVodeSetUserData(mem, this), "CVodeSetUserData");
      A = SUNDenseMatrix(n, n, ctx);
      LS = SUNLinSol_Dense(y, A, ctx);
      check(CVodeSetLinearSolver(mem, LS, A), "CVodeSetLinearSolver");
      if (nroots > 0) {
        check(CVodeRootInit(mem, nroots, g), "CVodeRootInit");
        std::vector<int> dir(nroots);
        s.root_directions(dir.data());
        check(CVodeSetRootDirection(mem, dir.data()), "CVodeSetRootDirection");
        check(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");
      }
      if (nquad > 0) {
        yQ = N_VNew_Serial(nquad, ctx);
        N_VConst(0.0, yQ);
        check(CVodeQuadInit(mem, fQ, yQ), "CVodeQuadInit");
      }
      ++creations;
    } else {
      std::copy(x0, x0 + n, N_VGetArrayPointer(y));
      check(CVodeReInit(mem, t0, y), "CVodeReInit");
      if (nquad > 0) {
        N_VConst(0.0, yQ);
        check(CVodeQuadReInit(mem, yQ), "CVodeQuadReInit");
      }
    }
    scales.assign(n, 1.0);
    own_jacobian = s.state_scales(scales.data());
    check(CVodeSetJacFn(mem, own_jacobian ? jac : nullptr), "CVodeSetJacFn");
    check(CVodeSStolerances(mem, o.rtol, o.atol), "CVodeSStolerances");
    if (nquad > 0) {
      check(CVodeQuadSStolerances(mem, o.rtol, o.atol), "CVodeQuadSStolerances");
      check(CVodeSetQuadErrCon(mem, SUNTRUE), "CVodeSetQuadErrCon");
    }
    check(CVodeSetMaxNumSteps(mem, o.max_steps), "CVodeSetMaxNumSteps");
    check(CVodeSetStopTime(mem, o.t_end), "CVodeSetStopTime");
  }

  void accumulate(IntegratorStats& st) {
    long v = 0;
    CVodeGetNumSteps(mem, &v); st.steps += v;
    CVodeGetNumRhsEvals(mem, &v); st.rhs_evals += v;
    CVodeGetNumLinRhsEvals(mem, &v); st.rhs_evals_jac += v + jac_rhs_evals;
    jac_rhs_evals = 0;
    CVodeGetNumJacEvals(mem, &v); st.jac_evals += v;
    CVodeGetNumLinSolvSetups(mem, &v); st.lin_setups += v;
    CVodeGetNumGEvals(mem, &v); st.root_evals += v;
    CVodeGetNumErrTestFails(mem, &v); st.err_test_fails += v;
    CVodeGetNumNonlinSolvIters(mem, &v); st.nonlin_iters += v;
    CVodeGetNumNonlinSolvConvFails(mem, &v); st.nonlin_conv_fails += v;
  }
};

Integrator::Integrator() : impl_(std::make_unique<Impl>()) {}
Integrator::~Integrator() = default;
int Integrator::creations() const { return impl_->creations; }

RunResult Integrator::run(HybridSystem& sys, const std::vector<double>& x0_in, int mode0, const IntegratorOptions& o) {
  const auto wall0 = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  RunResult res;
  const int nx = sys.size(), nq = sys.num_quadratures();
  std::vector<double> x(x0_in);
  sys.project(x.data());
  Trajectory& tr = res.traj;
  tr.nx = nx;
  tr.nq = nq;
  std::vector<double> qv(nq, 0.0), q_offset(nq, 0.0);
  auto record = [&](double t, const double* xs, int mode) {
    if (!o.record) return;
    tr.t.push_back(t);
    tr.mode.push_back(mode);
    tr.x.insert(tr.x.end(), xs, xs + nx);
    for (int i = 0; i < nq; ++i) tr.Q.push_back(q_offset[i] + qv[i]);
  };
  m.mode = mode0;
  m.last_error.clear();
  m.start(sys, o, o.t0, x.data());
  record(o.t0, x.data(), mode0);

  // One step at a time; the output grid is filled by CVODES's interpolant (CVodeGetDky), so
  // that an output point costs neither a step nor a root-function evaluation.
  const long n_grid = std::max<long>(1, static_cast<long>(std::ceil((o.t_end - o.t0) / o.output_dt - 1e-9)));
  auto grid_time = [&](long k) { return k >= n_grid ? o.t_end : o.t0 + static_cast<double>(k) * o.output_dt; };
  N_Vector ytmp = N_VClone(m.y), qtmp = nq > 0 ? N_VClone(m.yQ) : nullptr;
  long k = 1;
  double t = o.t0;
  int n_events = 0;
  auto fail = [&](double tf, const std::string& kind) {
    Event ev;
    ev.t = tf;
    ev.kind = kind;
    ev.terminal = true;
    ev.mode_before = ev.mode_after = m.mode;
    res.events.push_back(ev);
    res.outcome = RunOutcome::failed;
    res.failure = kind;
    return &res.events.back();
  };
  bool done = false;
  long steps_taken = 0;  // CV_ONE_STEP: CVodeSetMaxNumSteps bounds one call, this the run
  // Stall detection: the time reached kStallWindow steps ago (a ring buffer).
  constexpr long kStallWindow = 500;
  const double stall_advance = kStallWindow * 1e-10 * std::max(1.0, std::abs(o.t_end - o.t0));
  std::vector<double> t_hist(kStallWindow, -std::numeric_limits<double>::infinity());
  while (!done) {
    if (++steps_taken > o.max_steps) {
      Event* ev = fail(t, "too_many_steps");
      ev->data["max_steps"] = o.max_steps;
      break;
    }
    double& t_then = t_hist[static_cast<size_t>(steps_taken % kStallWindow)];
    if (t - t_then < stall_advance) {
      Event* ev = fail(t, "integration_stalled");
      ev->data["window_steps"] = kStallWindow;
      ev->data["advance_s"] = t - t_then;
      break;
    }
    t_then = t;
    const int flag = CVode(m.mem, o.t_end, m.y, &t, CV_ONE_STEP);
    if (flag < 0) {
      sunrealtype tc = t;
      CVodeGetCurrentTime(m.mem, &tc);
      t = tc;
      if (flag == CV_RHSFUNC_FAIL || flag == CV_REPTD_RHSFUNC_ERR || flag == CV_UNREC_RHSFUNC_ERR) {
        fail(tc, sys.failure_kind())->data["detail"] = sys.failure_detail();
      } else {
        Event* ev = fail(tc, "integrator_failure");
        ev->data["flag"] = CVodeGetReturnFlagName(flag);
        ev->data["detail"] = m.last_error;
      }
      break;
    }
    // Grid points passed by this step (up to the root time on a root return).
    while (k <= n_grid && grid_time(k) <= t) {
      const double tk = grid_time(k);
      CVodeGetDky(m.mem, tk, 0, ytmp);
      if (nq > 0) {
        CVodeGetQuadDky(m.mem, tk, 0, qtmp);
        std::copy(N_VGetArrayPointer(qtmp), N_VGetArrayPointer(qtmp) + nq, qv.begin());
      }
      const double* yk = N_VGetArrayPointer(ytmp);
      if (!std::all_of(yk, yk + nx, [](double v) { return std::isfinite(v); })) {
        fail(tk, "non_finite_state");
        done = true;
        break;
      }
      record(tk, yk, m.mode);
      ++k;
    }
    if (done) break;
    double* y = N_VGetArrayPointer(m.y);
    if (nq > 0) {
      sunrealtype tq;
      CVodeGetQuad(m.mem, &tq, m.yQ);  // at t (the root time on a root return)
      std::copy(N_VGetArrayPointer(m.yQ), N_VGetArrayPointer(m.yQ) + nq, qv.begin());
    }
    if (flag == CV_ROOT_RETURN) {
      record(t, y, m.mode);
      std::vector<int> found(sys.num_roots());
      CVodeGetRootInfo(m.mem, found.data());
      const size_t before = res.events.size();
      int mode = m.mode;
      const std::vector<double> y_before(y, y + nx);
      bool terminal = sys.on_roots(t, y, mode, found.data(), res.events);
      n_events += static_cast<int>(res.events.size() - before);
      if (!terminal && n_events > o.max_events) {
        Event* ev = fail(t, "zeno");
        ev->mode_before = ev->mode_after = mode;
        ev->data["events"] = n_events;
        ev->data["max_events"] = o.max_events;
        terminal = true;
      }
      // An event that changes neither the state nor the mode (e.g. the small-angle domain
      // left) needs no restart: CVODES goes on from its own state past the root. A restart
      // there would start on the root's zero, where round-off can report it again and again.
      if (!terminal && mode == m.mode && std::equal(y_before.begin(), y_before.end(), y)) continue;
      m.mode = mode;
      sys.project(y);
      record(t, y, m.mode);
      if (terminal) {
        res.outcome = RunOutcome::failed;
        for (const auto& ev : res.events)
          if (ev.terminal) { res.failure = ev.kind; break; }
        break;
      }
      m.accumulate(res.stats);
      ++res.stats.restarts;
      for (int i = 0; i < nq; ++i) q_offset[i] += qv[i];
      std::fill(qv.begin(), qv.end(), 0.0);
      m.start(sys, o, t, y);
      continue;
    }
    done = flag == CV_TSTOP_RETURN || t >= o.t_end;
  }
  N_VDestroy(ytmp);
  if (qtmp) N_VDestroy(qtmp);
  m.accumulate(res.stats);
  for (int i = 0; i < nq; ++i) q_offset[i] += qv[i];
  res.t_final = t;
  const double* y = N_VGetArrayPointer(m.y);
  res.x_final.assign(y, y + nx);
  res.mode_final = m.mode;
  res.stats.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace vff
