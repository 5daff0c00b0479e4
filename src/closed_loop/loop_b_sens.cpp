// Gain sensitivities of loop (B) (MODEL.md §10): the sensitivity right-hand side and the
// event derivatives for the saltation jump, both by forward-mode AD of the one
// implementation of the loop equations (LoopB::evaluate_t on ADp).
#include <vector>

#include "closed_loop/loop_b.hpp"

namespace vff {

void LoopB::seed(const double* x, int k0, int nb, const double* const* dx, bool with_params, ADp* xa,
                 GainsT<ADp>& Ga) const {
  const int nx = size();
  for (int i = 0; i < nx; ++i) {
    xa[i].value() = x[i];
    xa[i].derivatives().setZero();
    for (int l = 0; l < nb; ++l) xa[i].derivatives()(l) = dx[k0 + l][i];
  }
  const GainLayout layout(n_);
  const std::vector<double> gv = layout.pack(model_.ctrl.gains);
  std::vector<ADp> ga(gv.size());
  for (size_t j = 0; j < gv.size(); ++j) {
    ga[j].value() = gv[j];
    ga[j].derivatives().setZero();
  }
  if (with_params)
    for (int l = 0; l < nb && k0 + l < num_sensitivities(); ++l) ga[sens_params_[k0 + l]].derivatives()(l) = 1.0;
  Ga = layout.unpack(ga);
}

bool LoopB::sens_evaluate(double t, const double* x, int mode, int k0, int nb, const double* const* dirs, ADp* xa,
                          EvalT<ADp>& w, ADp* fa) {
  GainsT<ADp> Ga;
  seed(x, k0, nb, dirs, true, xa, Ga);
  if (!evaluate_t<ADp>(t, xa, mode, w, Ga)) return false;
  state_rate<ADp>(xa, w, fa);
  return true;
}

bool LoopB::sens_rhs(double t, const double* x, int mode, const double* const* S, double* const* Sdot) {
  const int nx = size();
  std::vector<ADp> xa(nx), fa(nx);
  EvalT<ADp> w;
  return for_lane_blocks(num_sensitivities(), [&](int k0, int nb) {
    if (!sens_evaluate(t, x, mode, k0, nb, S, xa.data(), w, fa.data())) return false;
    for (int l = 0; l < nb; ++l)
      for (int i = 0; i < nx; ++i) Sdot[k0 + l][i] = fa[i].derivatives()(l);
    return true;
  });
}

bool LoopB::event_derivatives(double t, const double* x_minus, int mode_minus, int /*mode_plus*/, const int* found,
                              const double* const* S, const double* f_minus, double* const* Rd, double* gd) {
  // The roots that change the state or the mode and let the run go on (MODEL.md §5):
  // impact (root 0, from free flight; a reset if the contact is rigid) and separation
  // (root 1, in contact; a mode switch only). Terminal roots stop the run.
  const bool rigid = model_.plant.contact.kind == ContactParams::Kind::rigid;
  int root = -1;
  bool reset = false;
  if (found[0] && mode_minus != Mode::contact) {
    root = 0;
    reset = rigid;
  } else if (found[1] && mode_minus == Mode::contact) {
    root = 1;
  }
  if (root < 0) return false;
  const int ns = num_sensitivities(), nx = size(), nd = ns + 1;
  std::vector<const double*> dirs(nd);
  for (int k = 0; k < ns; ++k) dirs[k] = S[k];
  dirs[ns] = f_minus;
  std::vector<ADp> xa(nx);
  for_lane_blocks(nd, [&](int k0, int nb) {
    GainsT<ADp> Ga;
    seed(x_minus, k0, nb, dirs.data(), true, xa.data(), Ga);
    EvalT<ADp> w;
    if (!evaluate_t<ADp>(t, xa.data(), mode_minus, w, Ga))
      throw std::runtime_error(std::string("loop (B) could not be evaluated at an event it had just evaluated: ") + event_name(fail_kind_));
    ADp g;
    if (rigid) {
      g = root == 0 ? w.cg.phi : w.lambda;
    } else {
      ADp phi_dot = ADp(0.0);
      for (int i = 0; i < n_; ++i) phi_dot += w.cg.grad(i) * xa[n_ + i];
      const ADp sw = compliant_switch(model_.plant.contact, w.cg.phi, phi_dot);
      g = root == 0 ? ADp(-sw) : sw;
    }
    if (reset) {
      ADp P, L;
      double v_in = 0;  // the same restitution as the event's (loop_b.cpp), from the values
      for (int i = 0; i < n_; ++i) v_in += value_of(w.cg.J_phi(i)) * value_of(xa[n_ + i]);
      impact_reset<ADp>(w, Ga.alpha, model_.plant.contact.restitution_at(std::abs(v_in)), xa.data(), P, L);
    }
    for (int l = 0; l < nb; ++l) {
      gd[k0 + l] = g.derivatives()(l);
      for (int i = 0; i < nx; ++i) Rd[k0 + l][i] = xa[i].derivatives()(l);
    }
    return true;
  });
  return true;
}

}  // namespace vff
