// TunedLoop: loop (B) with the tuning integrals of MODEL.md §10 appended to its state, and
// their gain sensitivities (the integrands by the same forward-mode AD as the loop).
#include <algorithm>
#include <cmath>

#include "tune/tune.hpp"

namespace vff {

namespace {
template <class S> S int_pow(const S& x, int p) {
  S r = x;
  for (int i = 1; i < p; ++i) r = r * x;
  return r;
}
}  // namespace

TunedLoop::TunedLoop(const Model& m, const TuningSpec& spec, std::vector<int> params)
    : loop_(m), spec_(spec), f_n_d_(m.ctrl.lambda_d / m.ctrl.goal_grad_norm), g_co_(m.g_co()) {
  loop_.set_sensitivity_parameters(std::move(params));
}

template <class S> void TunedLoop::true_errors(const S* x, const EvalT<S>& w, Vec6<S>& e_c, Vec6<S>& e_e) const {
  // True errors (MODEL.md §8), from the plant's hand pose and the estimate in the state.
  const Model& M = loop_.model();
  const int n = M.plant.robot.dof();
  const Pose<S> g_ho = w.kin.g_wh.inverse() * M.plant.target.g_wo.template cast<S>();
  e_c = err(Pose<S>(M.ctrl.g_d.inverse().template cast<S>() * g_ho));
  e_e = err(Pose<S>(pose_from_state_t<S>(x + 2 * n).inverse() * g_co_.template cast<S>()));
}

template <class S> void TunedLoop::integrands(const S* x, const EvalT<S>& w, int mode, S* out) const {
  const int n = loop_.model().plant.robot.dof();
  Vec6<S> e_c, e_e;
  true_errors<S>(x, w, e_c, e_e);
  S L = w.e_lambda * w.e_lambda * spec_.w_lambda;
  for (int i = 0; i < 6; ++i) L += e_e(i) * e_e(i) * spec_.w_e + e_c(i) * e_c(i) * spec_.w_c(i);
  for (int i = 0; i < n; ++i) L += w.tau(i) * w.tau(i) * spec_.w_tau;
  out[0] = L;
  S A_tau = S(0.0);
  if (spec_.tau_constraint())
    for (int i = 0; i < n; ++i) {
      const S u = w.tau(i) / spec_.tau_bound(i);
      A_tau += int_pow<S>(S(u * u), spec_.aggregate_p);
    }
  out[1] = A_tau;
  S A_f = S(0.0);
  if (spec_.overshoot >= 0 && mode == Mode::contact) {
    const S r = w.lambda / w.cg.grad_norm / ((1 + spec_.overshoot) * f_n_d_);
    A_f = int_pow<S>(S(r * r), spec_.aggregate_p);
  }
  out[2] = A_f;
}

template <class S> void TunedLoop::terminal_errors(const S* x, const EvalT<S>& w, S* u) const {
  Vec6<S> e_c, e_e;
  true_errors<S>(x, w, e_c, e_e);
  for (int i = 0; i < 6; ++i) {
    u[i] = e_c(i);
    u[6 + i] = e_e(i);
  }
  u[12] = w.e_lambda / loop_.model().ctrl.lambda_d;
}

bool TunedLoop::terminal_bound(double t, const double* xT, int mode, const double* S, std::vector<double>& g,
                               std::vector<double>* dg) {
  const int nx = loop_.size(), ns = num_sensitivities(), n_all = size();
  if (!loop_.rhs(t, xT, mode, std::vector<double>(n_all).data())) return false;
  const double r = spec_.terminal_error, a1 = std::asinh(1.0);
  double u[kTerminalComponents];
  terminal_errors<double>(xT, loop_.workspace(), u);
  // Each component within ±r, as two rows ±asinh(u/r) − asinh(1) ≤ 0: nearly linear in the
  // errors where they are near the bound (asinh(x) ≈ x), logarithmic far from it (a trial
  // step that leaves an error of 60 r gives 3.9, not 59). Not a bound on the squared norm:
  // where the gains cancel a slow mode's excitation the norm's feasible set is a valley 1 %
  // wide in ln K_s (docs/tuning.md) whose curvature a quasi-Newton model does not see; bounds
  // on the signed components make that valley a slab between two nearly parallel, flat rows.
  g.assign(kTerminalRows, 0.0);
  for (int i = 0; i < kTerminalComponents; ++i) {
    const double s = std::asinh(u[i] / r);
    g[2 * i] = s - a1;
    g[2 * i + 1] = -s - a1;
    if (!std::isfinite(s)) return false;
  }
  if (!dg) return true;
  dg->assign(static_cast<size_t>(kTerminalRows) * ns, 0.0);
  std::vector<const double*> dirs(ns);
  for (int k = 0; k < ns; ++k) dirs[k] = S + static_cast<size_t>(k) * n_all;  // the loop's part of s_k(T)
  std::vector<ADp> xa(nx), fa(nx);
  EvalT<ADp> w;
  return for_lane_blocks(ns, [&](int k0, int nb) {
    if (!loop_.sens_evaluate(t, xT, mode, k0, nb, dirs.data(), xa.data(), w, fa.data())) return false;
    ADp ua[kTerminalComponents];
    terminal_errors<ADp>(xa.data(), w, ua);
    for (int i = 0; i < kTerminalComponents; ++i) {
      const double scale = 1.0 / (r * std::sqrt(1.0 + (u[i] / r) * (u[i] / r)));
      for (int l = 0; l < nb; ++l) {
        const double d = ua[i].derivatives()(l) * scale;
        (*dg)[static_cast<size_t>(2 * i) * ns + k0 + l] = d;
        (*dg)[static_cast<size_t>(2 * i + 1) * ns + k0 + l] = -d;
      }
    }
    return true;
  });
}

bool TunedLoop::rhs(double t, const double* x, int mode, double* xdot) {
  if (!loop_.rhs(t, x, mode, xdot)) return false;
  integrands<double>(x, loop_.workspace(), mode, xdot + loop_.size());
  return std::isfinite(xdot[loop_.size()]);
}

bool TunedLoop::state_scales(double* s) const {
  std::fill(s, s + size(), 1.0);
  return loop_.state_scales(s);
}

std::vector<double> TunedLoop::initial_state(int& mode) const {
  std::vector<double> x = loop_.initial_state(mode);
  x.resize(size(), 0.0);
  return x;
}

bool TunedLoop::sens_rhs(double t, const double* x, int mode, const double* const* S, double* const* Sdot) {
  const int nx = loop_.size();
  std::vector<ADp> xa(nx), fa(nx);
  EvalT<ADp> w;
  return for_lane_blocks(num_sensitivities(), [&](int k0, int nb) {
    if (!loop_.sens_evaluate(t, x, mode, k0, nb, S, xa.data(), w, fa.data())) return false;
    ADp q[kExtra];
    integrands<ADp>(xa.data(), w, mode, q);
    for (int l = 0; l < nb; ++l) {
      for (int i = 0; i < nx; ++i) Sdot[k0 + l][i] = fa[i].derivatives()(l);
      for (int j = 0; j < kExtra; ++j) Sdot[k0 + l][nx + j] = q[j].derivatives()(l);
    }
    return true;
  });
}

bool TunedLoop::initial_torque_bound(const double* x0, int mode, double& g, std::vector<double>* dg) {
  const int n = loop_.model().plant.robot.dof(), nx = loop_.size(), ns = num_sensitivities();
  const int two_p = 2 * spec_.aggregate_p;
  if (!loop_.rhs(0.0, x0, mode, std::vector<double>(size()).data())) return false;
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += std::pow(loop_.workspace().tau(i) / spec_.tau_bound(i), two_p);
  g = std::log(sum) / two_p;
  if (!std::isfinite(g)) return false;
  if (!dg) return true;
  dg->assign(ns, 0.0);
  // x(0) is fixed: the directions are the gains alone (zero state parts).
  const std::vector<double> zero(nx, 0.0);
  std::vector<const double*> dirs(ns, zero.data());
  std::vector<ADp> xa(nx), fa(nx);
  EvalT<ADp> w;
  return for_lane_blocks(ns, [&](int k0, int nb) {
    if (!loop_.sens_evaluate(0.0, x0, mode, k0, nb, dirs.data(), xa.data(), w, fa.data())) return false;
    // d/dk ln(Σ u_i^{2p})/(2p) = Σ u_i^{2p−1} du_i / Σ u_i^{2p}, u_i = τ_i/τ_max,i.
    for (int i = 0; i < n; ++i) {
      const double u = w.tau(i).value() / spec_.tau_bound(i);
      const double c = std::pow(u, two_p - 1) / sum / spec_.tau_bound(i);
      for (int l = 0; l < nb; ++l) (*dg)[k0 + l] += c * w.tau(i).derivatives()(l);
    }
    return true;
  });
}

bool TunedLoop::event_derivatives(double t, const double* x_minus, int mode_minus, int mode_plus, const int* found,
                                  const double* const* S, const double* f_minus, double* const* Rd, double* gd) {
  if (!loop_.event_derivatives(t, x_minus, mode_minus, mode_plus, found, S, f_minus, Rd, gd)) return false;
  // The integrals are not reset (R is the identity on them) and no root depends on them.
  const int ns = num_sensitivities(), nx = loop_.size();
  for (int j = 0; j < kExtra; ++j) {
    for (int k = 0; k < ns; ++k) Rd[k][nx + j] = S[k][nx + j];
    Rd[ns][nx + j] = f_minus[nx + j];
  }
  return true;
}

template void TunedLoop::integrands<double>(const double*, const EvalT<double>&, int, double*) const;
template void TunedLoop::integrands<ADp>(const ADp*, const EvalT<ADp>&, int, ADp*) const;
template void TunedLoop::terminal_errors<double>(const double*, const EvalT<double>&, double*) const;
template void TunedLoop::terminal_errors<ADp>(const ADp*, const EvalT<ADp>&, ADp*) const;

}  // namespace vff
