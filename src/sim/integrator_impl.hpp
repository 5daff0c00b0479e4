// Integrator::Impl: the CVODES memory that an Integrator owns and reuses across runs, its
// callbacks and its (re)initialisation. Private to hybrid.cpp (no other file includes it).
#pragma once

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/hybrid.hpp"

namespace vff {

struct Integrator::Impl {
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr, yQ = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  int n = -1, nroots = -1, nquad = -1, nsens = 0;
  N_Vector* yS = nullptr;  ///< nsens sensitivity vectors (only when a run asks for them)
  long sens_calls = 0;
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
    if (yS) N_VDestroyVectorArray(yS, nsens);
    mem = nullptr; LS = nullptr; A = nullptr; y = nullptr; yQ = nullptr; yS = nullptr; nsens = 0;
  }

  static int f(sunrealtype t, N_Vector y, N_Vector ydot, void* ud) {
    auto* self = static_cast<Impl*>(ud);
    return self->sys->rhs(t, N_VGetArrayPointer(y), self->mode, N_VGetArrayPointer(ydot)) ? 0 : -1;
  }
  static int fQ(sunrealtype t, N_Vector y, N_Vector qdot, void* ud) {
    auto* self = static_cast<Impl*>(ud);
    return self->sys->quadrature_rhs(t, N_VGetArrayPointer(y), self->mode, N_VGetArrayPointer(qdot)) ? 0 : -1;
  }
  static int fS(int Ns, sunrealtype t, N_Vector y, N_Vector, N_Vector* yS, N_Vector* ySdot, void* ud, N_Vector,
                N_Vector) {
    auto* self = static_cast<Impl*>(ud);
    std::vector<const double*> S(Ns);
    std::vector<double*> Sd(Ns);
    for (int k = 0; k < Ns; ++k) {
      S[k] = N_VGetArrayPointer(yS[k]);
      Sd[k] = N_VGetArrayPointer(ySdot[k]);
    }
    ++self->sens_calls;
    return self->sys->sens_rhs(t, N_VGetArrayPointer(y), self->mode, S.data(), Sd.data()) ? 0 : 1;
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
  /// S0: ns × nx sensitivities at t0 (ns = 0: none; the CVODES memory of a run without
  /// sensitivities never sees a sensitivity call).
  void start(HybridSystem& s, const IntegratorOptions& o, double t0, const double* x0, int ns = 0,
             const double* S0 = nullptr) {
    sys = &s;
    const int nx = s.size(), nr = s.num_roots(), nq = s.num_quadratures();
    if (!mem || nx != n || nr != nroots || nq != nquad || o.adams != adams || ns != nsens) {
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
      if (ns > 0) {
        nsens = ns;
        yS = N_VCloneVectorArray(ns, y);
        for (int k = 0; k < ns; ++k) std::copy(S0 + k * n, S0 + (k + 1) * n, N_VGetArrayPointer(yS[k]));
        check(CVodeSensInit(mem, ns, CV_STAGGERED, fS, yS), "CVodeSensInit");
      }
      ++creations;
    } else {
      std::copy(x0, x0 + n, N_VGetArrayPointer(y));
      check(CVodeReInit(mem, t0, y), "CVodeReInit");
      if (nquad > 0) {
        N_VConst(0.0, yQ);
        check(CVodeQuadReInit(mem, yQ), "CVodeQuadReInit");
      }
      if (ns > 0) {
        for (int k = 0; k < ns; ++k) std::copy(S0 + k * n, S0 + (k + 1) * n, N_VGetArrayPointer(yS[k]));
        check(CVodeSensReInit(mem, CV_STAGGERED, yS), "CVodeSensReInit");
      }
    }
    if (ns > 0) {
      std::vector<double> pbar(ns, 1.0);
      for (int k = 0; k < ns && k < static_cast<int>(o.sens_scale.size()); ++k)
        pbar[k] = std::max(std::abs(o.sens_scale[k]), 1e-300);
      check(CVodeSetSensParams(mem, nullptr, pbar.data(), nullptr), "CVodeSetSensParams");
      if (o.sens_error_components < 0 || o.sens_error_components >= n) {
        check(CVodeSensEEtolerances(mem), "CVodeSensEEtolerances");
      } else {
        // As CVodeSensEEtolerances (atol / |p̄_k|), with the excluded components' weights ~0.
        N_Vector* abs_tol = N_VCloneVectorArray(ns, y);
        for (int k = 0; k < ns; ++k) {
          double* a = N_VGetArrayPointer(abs_tol[k]);
          for (int j = 0; j < n; ++j) a[j] = j < o.sens_error_components ? o.atol / pbar[k] : 1e300;
        }
        const int flag = CVodeSensSVtolerances(mem, o.rtol, abs_tol);
        N_VDestroyVectorArray(abs_tol, ns);
        check(flag, "CVodeSensSVtolerances");
      }
      check(CVodeSetSensErrCon(mem, SUNTRUE), "CVodeSetSensErrCon");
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

}  // namespace vff
