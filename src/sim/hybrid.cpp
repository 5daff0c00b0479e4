#include "sim/hybrid.hpp"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <chrono>
#include <cmath>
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
    CVodeGetNumLinRhsEvals(mem, &v); st.rhs_evals_jac += v;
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

  const long n_grid = std::max<long>(1, static_cast<long>(std::ceil((o.t_end - o.t0) / o.output_dt - 1e-9)));
  long k = 1;
  double t = o.t0;
  int n_events = 0;
  while (true) {
    const double tout = k >= n_grid ? o.t_end : o.t0 + static_cast<double>(k) * o.output_dt;
    const int flag = CVode(m.mem, tout, m.y, &t, CV_NORMAL);
    double* y = N_VGetArrayPointer(m.y);
    if (nq > 0 && flag >= 0) {
      sunrealtype tq;
      CVodeGetQuad(m.mem, &tq, m.yQ);
      std::copy(N_VGetArrayPointer(m.yQ), N_VGetArrayPointer(m.yQ) + nq, qv.begin());
    }
    if (flag == CV_ROOT_RETURN) {
      record(t, y, m.mode);
      std::vector<int> found(sys.num_roots());
      CVodeGetRootInfo(m.mem, found.data());
      const size_t before = res.events.size();
      int mode = m.mode;
      bool terminal = sys.on_roots(t, y, mode, found.data(), res.events);
      n_events += static_cast<int>(res.events.size() - before);
      if (!terminal && n_events > o.max_events) {
        Event ev;
        ev.t = t;
        ev.kind = "zeno";
        ev.terminal = true;
        ev.mode_before = ev.mode_after = mode;
        ev.data["events"] = n_events;
        ev.data["max_events"] = o.max_events;
        res.events.push_back(ev);
        terminal = true;
      }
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
      IntegratorOptions o2 = o;
      m.start(sys, o2, t, y);
      continue;
    }
    if (flag < 0) {
      sunrealtype tc = t;
      CVodeGetCurrentTime(m.mem, &tc);
      Event ev;
      ev.t = tc;
      ev.terminal = true;
      ev.mode_before = ev.mode_after = m.mode;
      if (flag == CV_RHSFUNC_FAIL || flag == CV_REPTD_RHSFUNC_ERR || flag == CV_UNREC_RHSFUNC_ERR) {
        ev.kind = sys.failure_kind();
        ev.data["detail"] = sys.failure_detail();
      } else {
        ev.kind = "integrator_failure";
        ev.data["flag"] = CVodeGetReturnFlagName(flag);
        ev.data["detail"] = m.last_error;
      }
      res.events.push_back(ev);
      res.outcome = RunOutcome::failed;
      res.failure = ev.kind;
      t = tc;
      break;
    }
    // CV_SUCCESS or CV_TSTOP_RETURN
    bool finite = true;
    for (int i = 0; i < nx; ++i) finite = finite && std::isfinite(y[i]);
    if (!finite) {
      Event ev;
      ev.t = t;
      ev.kind = "non_finite_state";
      ev.terminal = true;
      ev.mode_before = ev.mode_after = m.mode;
      res.events.push_back(ev);
      res.outcome = RunOutcome::failed;
      res.failure = ev.kind;
      break;
    }
    record(t, y, m.mode);
    if (k >= n_grid || t >= o.t_end) break;
    ++k;
  }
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
