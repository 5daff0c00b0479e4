// The tuning objective and constraints of MODEL.md §10 as augmented states of loop (B),
// with their gain sensitivities (see tune.hpp).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "closed_loop/simulate.hpp"
#include "scenario/format.hpp"
#include "tune/tune.hpp"

namespace vff {

namespace {
constexpr double kLogFloor = 1e-12;  ///< ε in ln(A/δ + ε): a constraint never evaluated as −∞
/// Refinement starts of D<=0 in the start's estimate of c* (the branches of the c* constraint).
constexpr int kBranchStarts = 8;
/// Two D<=0 minima whose level and ∂c/∂K_e agree to this (relative) are mirror images: one branch.
constexpr double kMirrorTol = 1e-6;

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
  if (spec_.tau_max > 0)
    for (int i = 0; i < n; ++i) {
      const S u = w.tau(i) / spec_.tau_max;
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

template <class S> S TunedLoop::terminal_errors(const S* x, const EvalT<S>& w) const {
  Vec6<S> e_c, e_e;
  true_errors<S>(x, w, e_c, e_e);
  const S r = w.e_lambda / loop_.model().ctrl.lambda_d;
  S sum = r * r;
  for (int i = 0; i < 6; ++i) sum += e_c(i) * e_c(i) + e_e(i) * e_e(i);
  return sum;
}

bool TunedLoop::terminal_bound(double t, const double* xT, int mode, const double* S, double& g,
                               std::vector<double>* dg) {
  const int nx = loop_.size(), ns = num_sensitivities(), n_all = size();
  if (!loop_.rhs(t, xT, mode, std::vector<double>(n_all).data())) return false;
  const double r2 = spec_.terminal_error * spec_.terminal_error;
  const double sum = terminal_errors<double>(xT, loop_.workspace());
  // Linear in the squared errors: a logarithm would be the noise floor's at converged errors
  // (~1e-11 on paper_fig4, where its gradient is integration noise divided by 1e-22).
  g = sum / r2 - 1.0;
  if (!std::isfinite(g)) return false;
  if (!dg) return true;
  dg->assign(ns, 0.0);
  std::vector<const double*> dirs(ns);
  for (int k = 0; k < ns; ++k) dirs[k] = S + static_cast<size_t>(k) * n_all;  // the loop's part of s_k(T)
  std::vector<ADp> xa(nx), fa(nx);
  EvalT<ADp> w;
  return for_lane_blocks(ns, [&](int k0, int nb) {
    if (!loop_.sens_evaluate(t, xT, mode, k0, nb, dirs.data(), xa.data(), w, fa.data())) return false;
    const ADp e = terminal_errors<ADp>(xa.data(), w);
    for (int l = 0; l < nb; ++l) (*dg)[k0 + l] = e.derivatives()(l) / r2;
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
  for (int i = 0; i < n; ++i) sum += std::pow(loop_.workspace().tau(i) / spec_.tau_max, two_p);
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
    // d/dk ln(Σ u_i^{2p})/(2p) = Σ u_i^{2p−1} du_i / Σ u_i^{2p}, u_i = τ_i/τ_max.
    for (int i = 0; i < n; ++i) {
      const double u = w.tau(i).value() / spec_.tau_max;
      const double c = std::pow(u, two_p - 1) / sum / spec_.tau_max;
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

// ---------------------------------------------------------------------------------------

TuneProblem::TuneProblem(const Model& m, const roa::EstimatorRoaOptions& level_options) : model_(m) {
  if (m.sim.loop != LoopKind::B) throw std::invalid_argument(m.source + ": tuning: needs simulation.model B");
  const int n = m.plant.robot.dof();
  for (const std::string& g : m.tuning.free) {
    if (g == "K_s")
      for (int i = 0; i < n; ++i) free_.push_back(i);
    if (g == "k_F") free_.push_back(n);
    if (g == "alpha") free_.push_back(n + 1);
    if (g == "K_c")
      for (int i = 0; i < 6; ++i) free_.push_back(n + 2 + i);
    if (g == "K_e")
      for (int i = 0; i < 6; ++i) free_.push_back(K_e_first() + i);
  }
  std::sort(free_.begin(), free_.end());
  if (free_.empty()) throw std::invalid_argument(m.source + ": tuning.free: no gain to tune");
  starts_.push_back(m.init.g_ee);
  for (const auto& g : m.tuning.extra_g_ee) starts_.push_back(g);
  if (level_constraint()) init_level(level_options);
}

struct TuneProblem::LevelCache {
  std::mutex mutex;
  std::map<std::array<double, 6>, Level> by_K_e;
};

void TuneProblem::init_level(const roa::EstimatorRoaOptions& o) {
  const double c_req = model_.tuning.c_req;
  const std::string key = model_.source + ": tuning.c_req: ";
  // More refinement starts than `vff roa estimator` uses: each distinct D<=0 minimum is a branch to follow.
  roa::EstimatorRoaOptions o0 = o;
  if (o0.refine_per_condition > 0) o0.refine_per_condition = std::max(o0.refine_per_condition, kBranchStarts);
  level0_ = std::make_shared<const roa::EstimatorRoa>(roa::estimate_c_star(model_, o0));
  const roa::EstimatorRoa& R = *level0_;
  if (R.outcome == roa::EstimatorRoaOutcome::true_feature_behind_camera)
    throw std::invalid_argument(key + "the certified set is empty whatever K_e (" + R.message + ")");
  for (int q = 0; q < roa::kEstimatorConditions; ++q) {
    const roa::ConditionMinimum& cm = R.per_condition[q];
    if (q != static_cast<int>(roa::EstimatorCondition::D_nonpositive) && cm.found && cm.E < c_fixed_) {
      c_fixed_ = cm.E;
      fixed_binding_ = cm.condition;
    }
  }
  if (c_fixed_ < c_req)
    throw std::invalid_argument(key + shortest(c_req) + " exceeds " + shortest(c_fixed_) + ", the level at which " +
                                fixed_binding_ + " is violated, which does not depend on K_e: no gains can meet it");
  cache_ = std::make_shared<LevelCache>();
  level_opts_ = o;
  // The branches of D<=0: the distinct minima the refinement reached, lowest first (the
  // paper's symmetric features give ties: two branches at one level).
  std::vector<const roa::IpoptSolveRecord*> ends;
  for (const roa::IpoptSolveRecord& s : R.solves)
    if (s.condition == condition_name(roa::EstimatorCondition::D_nonpositive) && s.verified) ends.push_back(&s);
  std::stable_sort(ends.begin(), ends.end(), [](auto* a, auto* b) { return a->E_end < b->E_end; });
  // A mirror image (the same level and the same ∂c/∂K_e: D = Σ K_i e_i ê_i is unchanged when
  // e and ê flip together) is the same function of diagonal K_e: one row, not two identical ones.
  std::vector<std::pair<double, Vec6d>> seen;
  for (const roa::IpoptSolveRecord* s : ends) {
    bool distinct = true;
    for (const Pose<double>& b : branches_) distinct = distinct && roa::pose_distance(b, s->g_end) > roa::kDistinctMinima;
    if (!distinct) continue;
    const Vec6d d = roa::level_derivative(model_, s->g_end).dE_dK_e;
    for (const auto& [E, dE] : seen)
      distinct = distinct && !(std::abs(E - s->E_end) <= kMirrorTol * E && (d - dE).norm() <= kMirrorTol * dE.norm());
    if (!distinct) continue;
    seen.emplace_back(s->E_end, d);
    branches_.push_back(s->g_end);
  }
  const roa::ConditionMinimum& d0 = R.per_condition[static_cast<int>(roa::EstimatorCondition::D_nonpositive)];
  if (branches_.empty() && d0.found) branches_.push_back(d0.g_ee);  // refinement off: the sampled minimum
  const bool K_e_free = std::any_of(free_.begin(), free_.end(), [&](int i) { return i >= K_e_first(); });
  if (!K_e_free && R.c_effective < c_req)
    throw std::invalid_argument(key + shortest(c_req) + " exceeds c* = " + shortest(R.c_effective) + " (" + R.binding +
                                ") and K_e is not in tuning.free: no tuned gain can change c*");
}

TuneProblem::Level TuneProblem::level(const std::vector<double>& k) const {
  if (!level0_) throw std::logic_error("TuneProblem::level: tuning.c_req is not set");
  const Model mk = with_gains(k);
  const Vec6d& K = mk.ctrl.gains.K_e;
  const std::array<double, 6> key{K(0), K(1), K(2), K(3), K(4), K(5)};
  {
    const std::lock_guard<std::mutex> lock(cache_->mutex);
    if (const auto it = cache_->by_K_e.find(key); it != cache_->by_K_e.end()) return it->second;
  }
  // Each branch of D<=0 followed from its minimiser at the start: a smooth function of K_e
  // (always from the same start, whatever was evaluated before).
  Level L;
  L.ok = true;
  L.c = c_fixed_;
  L.binding = fixed_binding_;
  for (const Pose<double>& start : branches_) {
    const roa::TrackedMinimum T = roa::track_minimum(mk, roa::EstimatorCondition::D_nonpositive, start, level_opts_);
    if (!T.ok) {
      L.ok = false;
      break;
    }
    L.branch_c.push_back(T.E);
    L.branch_dc.push_back(T.dE_dK_e);
    if (T.E < L.c) {
      L.c = T.E;
      L.binding = condition_name(roa::EstimatorCondition::D_nonpositive);
    }
  }
  const std::lock_guard<std::mutex> lock(cache_->mutex);
  cache_->by_K_e.emplace(key, L);
  return L;
}

TuneProblem TuneProblem::with_tolerances(double rtol, double atol) const {
  TuneProblem p = *this;
  p.model_.tuning.rtol = rtol;
  p.model_.tuning.atol = atol;
  return p;
}

std::vector<double> TuneProblem::initial_free() const {
  const std::vector<double> v = gains_to_vector(model_.ctrl.gains);
  std::vector<double> k;
  for (int i : free_) k.push_back(v[i]);
  return k;
}

void TuneProblem::bounds(std::vector<double>& lower, std::vector<double>& upper) const {
  lower.assign(free_.size(), model_.tuning.lower);
  upper.assign(free_.size(), model_.tuning.upper);
}

std::string TuneProblem::name(int i) const { return gain_name(free_[i], model_.plant.robot.dof()); }

Model TuneProblem::with_gains(const std::vector<double>& k) const {
  Model m = model_;
  std::vector<double> v = gains_to_vector(m.ctrl.gains);
  for (size_t j = 0; j < free_.size(); ++j) v[free_[j]] = k[j];
  m.ctrl.gains = gains_from_vector(v, m.plant.robot.dof());
  return m;
}

int TuneProblem::threads() const {
  const int hw = std::max(1u, std::thread::hardware_concurrency());
  const int want = model_.tuning.threads > 0 ? model_.tuning.threads : hw;
  return std::max(1, std::min(want, num_initial_conditions()));
}

namespace {
/// One initial condition's contribution.
struct ConditionEval {
  bool ok = false;
  std::string failure;
  double J = 0, A_tau = 0, A_f = 0, g_tau0 = 0, g_T = 0;
  std::vector<double> dJ, dA_tau, dA_f, dg_tau0, dg_T;
  double peak_tau = 0, peak_overshoot = -1;
  long sens_calls = 0, rhs_evals = 0;
};
}  // namespace

TuneEval TuneProblem::evaluate_ex(const std::vector<double>& k, bool gradients, bool saltation, bool peaks) const {
  const auto wall0 = std::chrono::steady_clock::now();
  const TuningSpec& sp = model_.tuning;
  const int nc = num_initial_conditions(), nf = num_free();
  const Model base = with_gains(k);
  std::vector<ConditionEval> out(nc);
  auto run_one = [&](int c) {
    Model mc = base;
    mc.init.g_ee = starts_[c];
    TunedLoop sys(mc, sp, gradients ? free_ : std::vector<int>{});
    int mode = 0;
    const std::vector<double> x0 = sys.initial_state(mode);
    IntegratorOptions o = integrator_options(mc);
    o.t_end = sp.t_end;
    o.output_dt = std::min(o.output_dt, sp.t_end);
    o.rtol = sp.rtol;
    o.atol = sp.atol;
    o.record = peaks;
    o.sensitivities = gradients;
    o.saltation = saltation;
    if (gradients) {
      o.sens_scale = k;
      // Every sensitivity component is error-controlled (excluding the appended integrals
      // saves ~4% of the steps on the paper scenario, not worth a less controlled gradient).
    }
    Integrator integ;
    ConditionEval& e = out[c];
    if (tau_constraint() && !sys.initial_torque_bound(x0.data(), mode, e.g_tau0, gradients ? &e.dg_tau0 : nullptr)) {
      e.failure = "loop (B) cannot be evaluated at t = 0: " + sys.failure_kind();
      return;
    }
    RunResult r;
    try {
      r = integ.run(sys, x0, mode, o);
    } catch (const std::exception& ex) {
      e.failure = std::string("integrator: ") + ex.what();
      return;
    }
    e.rhs_evals = r.stats.rhs_evals + r.stats.rhs_evals_jac;
    e.sens_calls = r.sens_rhs_evals;
    if (r.outcome != RunOutcome::finished) {
      e.failure = r.failure + " at t = " + std::to_string(r.t_final) + " s";
      return;
    }
    const int nx = sys.loop().size();
    e.J = r.x_final[nx];
    e.A_tau = r.x_final[nx + 1];
    e.A_f = r.x_final[nx + 2];
    if (gradients) {
      const int n_all = sys.size();
      for (int j = 0; j < nf; ++j) {
        e.dJ.push_back(r.sens_final[j * n_all + nx]);
        e.dA_tau.push_back(r.sens_final[j * n_all + nx + 1]);
        e.dA_f.push_back(r.sens_final[j * n_all + nx + 2]);
      }
    }
    if (terminal_constraint() &&
        !sys.terminal_bound(r.t_final, r.x_final.data(), r.mode_final, gradients ? r.sens_final.data() : nullptr,
                            e.g_T, gradients ? &e.dg_T : nullptr)) {
      e.failure = "loop (B) cannot be evaluated at T: " + sys.failure_kind();
      return;
    }
    if (peaks) {
      const double f_n_d = mc.ctrl.lambda_d / mc.ctrl.goal_grad_norm;
      for (size_t i = 0; i < r.traj.rows(); ++i) {
        EvalB w;
        if (!sys.loop().evaluate(r.traj.t[i], r.traj.state(i), r.traj.mode[i], w)) continue;
        e.peak_tau = std::max(e.peak_tau, w.tau.cwiseAbs().maxCoeff());
        if (r.traj.mode[i] == Mode::contact)
          e.peak_overshoot = std::max(e.peak_overshoot, w.lambda / w.cg.grad_norm / f_n_d - 1.0);
      }
    }
    e.ok = std::isfinite(e.J) && std::isfinite(e.A_tau) && std::isfinite(e.A_f);
    if (!e.ok) e.failure = "non-finite objective";
  };
  // c(K_e) is one Ipopt solve, independent of the integrations: on a core of its own if there is one.
  std::future<Level> level_f;
  if (level_constraint()) {
    const bool spare = std::thread::hardware_concurrency() > 1 && model_.tuning.threads != 1;
    level_f = std::async(spare ? std::launch::async : std::launch::deferred, [this, &k] { return level(k); });
  }
  const int nt = threads();
  if (nt <= 1) {
    for (int c = 0; c < nc; ++c) run_one(c);
  } else {
    std::atomic<int> next{0};
    std::vector<std::thread> pool;
    for (int t = 0; t < nt; ++t)
      pool.emplace_back([&] {
        for (int c = next++; c < nc; c = next++) run_one(c);
      });
    for (auto& th : pool) th.join();
  }

  // Sum in the fixed order of the conditions: the same bits whatever the thread count.
  TuneEval ev;
  ev.ok = true;
  const double two_p = 2.0 * sp.aggregate_p, delta = sp.aggregate_window;
  if (gradients) {
    ev.grad.assign(nf, 0.0);
    ev.jac.assign(static_cast<size_t>(num_constraints()) * nf, 0.0);
  }
  int row = 0;
  auto add_constraint = [&](double A, const std::vector<double>& dA) {
    ev.constraints.push_back(std::log(A / delta + kLogFloor) / two_p);
    if (gradients)
      for (int j = 0; j < nf; ++j) ev.jac[row * nf + j] = dA[j] / (delta * (A / delta + kLogFloor) * two_p);
    ++row;
  };
  for (int c = 0; c < nc; ++c) {
    const ConditionEval& e = out[c];
    ev.sens_rhs_evals += e.sens_calls;
    ev.rhs_evals += e.rhs_evals;
    if (!e.ok) {
      if (ev.ok) ev.failure = "initial condition " + std::to_string(c) + ": " + e.failure;
      ev.ok = false;
      continue;
    }
    ev.objective += e.J;
    if (gradients)
      for (int j = 0; j < nf; ++j) ev.grad[j] += e.dJ[j];
    if (tau_constraint()) {
      add_constraint(e.A_tau, e.dA_tau);
      ev.constraints.push_back(e.g_tau0);
      if (gradients)
        for (int j = 0; j < nf; ++j) ev.jac[row * nf + j] = e.dg_tau0[j];
      ++row;
    }
    if (overshoot_constraint()) add_constraint(e.A_f, e.dA_f);
    if (terminal_constraint()) {
      ev.constraints.push_back(e.g_T);
      if (gradients)
        for (int j = 0; j < nf; ++j) ev.jac[row * nf + j] = e.dg_T[j];
      ++row;
    }
    ev.peak_tau.push_back(e.peak_tau);
    ev.peak_overshoot.push_back(e.peak_overshoot);
  }
  if (level_constraint()) {
    const Level L = level_f.get();
    ev.level = L.c;
    ev.level_binding = L.binding;
    ev.level_branches = L.branch_c;
    if (!L.ok) {
      if (ev.ok) ev.failure = "c*: a D<=0 minimum could not be followed to these K_e";
      ev.ok = false;
    } else {
      // One row per branch: 1 − min(c_b, c_fixed)/c_req (the minimum of the branches is not smooth).
      const double c_req = sp.c_req;
      const int K_e0 = K_e_first();
      for (size_t b = 0; b < L.branch_c.size(); ++b) {
        const bool binds = L.branch_c[b] < c_fixed_;
        ev.constraints.push_back(1.0 - std::min(L.branch_c[b], c_fixed_) / c_req);
        if (gradients && binds)
          for (int j = 0; j < nf; ++j)
            if (free_[j] >= K_e0) ev.jac[row * nf + j] = -L.branch_dc[b](free_[j] - K_e0) / c_req;
        ++row;
      }
    }
  }
  ev.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return ev;
}

TuneEval TuneProblem::central_differences(const std::vector<double>& k, double h) const {
  const auto wall0 = std::chrono::steady_clock::now();
  const int nf = num_free(), m = num_constraints();
  TuneEval ev;
  ev.ok = true;
  ev.grad.assign(nf, 0.0);
  ev.jac.assign(static_cast<size_t>(m) * nf, 0.0);
  for (int j = 0; j < nf; ++j) {
    std::vector<double> kp = k, km = k;
    const double step = h * std::max(1.0, std::abs(k[j]));
    kp[j] += step;
    km[j] -= step;
    const TuneEval ep = evaluate_ex(kp, false), em = evaluate_ex(km, false);
    ev.rhs_evals += ep.rhs_evals + em.rhs_evals;
    if (!ep.ok || !em.ok) {
      ev.ok = false;
      ev.failure = !ep.ok ? ep.failure : em.failure;
      break;
    }
    const double dk = kp[j] - km[j];
    ev.grad[j] = (ep.objective - em.objective) / dk;
    for (int i = 0; i < m; ++i) ev.jac[i * nf + j] = (ep.constraints[i] - em.constraints[i]) / dk;
  }
  ev.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return ev;
}

template void TunedLoop::integrands<double>(const double*, const EvalT<double>&, int, double*) const;
template void TunedLoop::integrands<ADp>(const ADp*, const EvalT<ADp>&, int, ADp*) const;
template double TunedLoop::terminal_errors<double>(const double*, const EvalT<double>&) const;
template ADp TunedLoop::terminal_errors<ADp>(const ADp*, const EvalT<ADp>&) const;

}  // namespace vff
