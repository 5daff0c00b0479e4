// The Ipopt TNLP over the gains (MODEL.md §10) and the `tune` driver.
#include <IpIpoptApplication.hpp>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "common/progress.hpp"
#include "tune/tune.hpp"

namespace vff {

namespace {
using Ipopt::Index;
using Ipopt::Number;
constexpr Number kInf = 1e19;  ///< Ipopt's "no bound" (nlp_upper_bound_inf)

/// Evaluations are cached per point: Ipopt asks for f and g (and their derivatives) at the
/// same x in separate calls.
/// Ipopt works on y = ln k when every lower bound is positive (gains: passivity needs them
/// > 0), so that a step means the same relative change for a gain of 1 and one of 300; the
/// gradient is then ∂f/∂y = k ∂f/∂k. Otherwise on k itself.
class GainNlp : public Ipopt::TNLP {
 public:
  GainNlp(const GainProblem& p, OptimiseResult& r, int max_iter, Progress* progress)
      : p_(p), r_(r), max_iter_(max_iter), progress_(progress), t0_(std::chrono::steady_clock::now()) {
    std::vector<double> lo, hi;
    p_.bounds(lo, hi);
    log_ = std::all_of(lo.begin(), lo.end(), [](double l) { return l > 0; });
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = p_.num_free();
    m = p_.num_constraints();
    nnz_jac = n * m;
    nnz_h = 0;  // limited-memory Hessian
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    std::vector<double> lo, hi;
    p_.bounds(lo, hi);
    for (Index i = 0; i < n; ++i) {
      xl[i] = log_ ? std::log(lo[i]) : lo[i];
      xu[i] = log_ ? std::log(hi[i]) : hi[i];
    }
    for (Index i = 0; i < m; ++i) {
      gl[i] = -kInf;
      gu[i] = 0.0;
    }
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    const std::vector<double> k0 = p_.initial_free();
    std::vector<double> lo, hi;
    p_.bounds(lo, hi);
    for (Index i = 0; i < n; ++i) {
      const double k = std::clamp(k0[i], lo[i], hi[i]);
      x[i] = log_ ? std::log(k) : k;
    }
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    const TuneEval* e = at(n, x, false);
    if (!e) return false;
    f = e->objective;
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    const TuneEval* e = at(n, x, true);
    if (!e) return false;
    for (Index j = 0; j < n; ++j) g[j] = e->grad[j] * dk_dy(x, j);
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    const TuneEval* e = at(n, x, false);
    if (!e) return false;
    std::copy(e->constraints.begin(), e->constraints.begin() + m, g);
    return true;
  }
  bool eval_jac_g(Index n, const Number* x, bool, Index m, Index, Index* iRow, Index* jCol, Number* v) override {
    if (!v) {
      for (Index i = 0; i < m; ++i)
        for (Index j = 0; j < n; ++j) {
          iRow[i * n + j] = i;
          jCol[i * n + j] = j;
        }
      return true;
    }
    const TuneEval* e = at(n, x, true);
    if (!e) return false;
    for (Index i = 0; i < m; ++i)
      for (Index j = 0; j < n; ++j) v[i * n + j] = e->jac[i * n + j] * dk_dy(x, j);
    return true;
  }
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj, Number inf_pr, Number, Number, Number,
                             Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    TuneIteration it;
    it.iter = iter;
    it.restoration = mode == Ipopt::RestorationPhaseMode;  // obj and inf_pr are then the restoration problem's
    it.objective = obj;
    it.inf_pr = inf_pr;
    it.gains = last_value_x_;  // the accepted trial point is the last one whose value was asked for
    r_.history.push_back(it);
    if (progress_ && progress_->due()) show(it);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L, const Number* z_U, Index m,
                         const Number*, const Number* lambda, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities* cq) override {
    r_.k = gains(n, x);
    if (!cq || !z_L || !z_U || (m > 0 && !lambda)) return;
    IpoptFinal& f = r_.final;
    f.nlp_error = cq->unscaled_curr_nlp_error();
    f.dual_infeasibility = cq->unscaled_curr_dual_infeasibility(Ipopt::NORM_MAX);
    f.constraint_violation = cq->unscaled_curr_nlp_constraint_violation(Ipopt::NORM_MAX);
    f.complementarity = cq->unscaled_curr_complementarity(0.0, Ipopt::NORM_MAX);
    f.lambda.assign(lambda, lambda + m);
    f.z_lower.assign(z_L, z_L + n);
    f.z_upper.assign(z_U, z_U + n);
    f.log_variables = log_;
    f.known = true;
    // Ipopt has asked for the gradients at its last iterate (its dual infeasibility is made of
    // them); if the cache holds another point, the decomposition is left out, not recomputed.
    if (have_grad_ && grad_eval_.ok && grad_x_ == r_.k) {
      f.constraints.assign(grad_eval_.constraints.begin(), grad_eval_.constraints.begin() + m);
      f.lagrangian_gradient.assign(n, 0.0);
      for (Index j = 0; j < n; ++j) {
        double d = grad_eval_.grad[j];
        for (Index i = 0; i < m; ++i) d += lambda[i] * grad_eval_.jac[i * n + j];
        f.lagrangian_gradient[j] = d * dk_dy(x, j) - z_L[j] + z_U[j];
      }
    }
  }

 private:
  /// The gains at Ipopt's point x.
  std::vector<double> gains(Index n, const Number* x) const {
    std::vector<double> k(x, x + n);
    if (log_)
      for (double& v : k) v = std::exp(v);
    return k;
  }
  double dk_dy(const Number* x, Index j) const { return log_ ? std::exp(x[j]) : 1.0; }

  /// The evaluation at x (with gradients if asked), from the cache or computed; null if
  /// the point cannot be evaluated (Ipopt then cuts the step).
  const TuneEval* at(Index n, const Number* x, bool gradients) {
    const std::vector<double> k = gains(n, x);
    if (!gradients) last_value_x_ = k;
    if (have_grad_ && k == grad_x_) return grad_eval_.ok ? &grad_eval_ : nullptr;
    if (!gradients && have_value_ && k == value_x_) return value_eval_.ok ? &value_eval_ : nullptr;
    TuneEval e = p_.evaluate(k, gradients);
    if (gradients) ++r_.gradient_evaluations;
    ++r_.evaluations;
    if (!e.ok) ++r_.failed_evaluations;
    // The best feasible point evaluated, whatever Ipopt's last iterate (what the intermediate
    // callback reports in the restoration phase is not this problem's objective).
    if (feasible(e) && e.objective < r_.best_objective) {
      r_.best_objective = e.objective;
      r_.best_k = k;
      r_.best_evaluation = r_.evaluations;
    }
    if (gradients) {
      grad_eval_ = std::move(e);
      grad_x_ = k;
      have_grad_ = true;
      return grad_eval_.ok ? &grad_eval_ : nullptr;
    }
    value_eval_ = std::move(e);
    value_x_ = k;
    have_value_ = true;
    return value_eval_.ok ? &value_eval_ : nullptr;
  }

  /// "Ipopt iteration 3/30  objective 0.0123  best feasible 0.012  (7 evaluations, 4.1 s)":
  /// the iterate's objective and the lowest of a feasible point evaluated so far.
  void show(const TuneIteration& it) const {
    std::string t = "Ipopt iteration ";  // appended: GCC 12 warns (-Wrestrict) on "literal" + std::string
    t += std::to_string(it.iter);
    t += '/';
    t += std::to_string(max_iter_);
    t += it.restoration ? " (restoration)  objective " : "  objective ";
    t += progress_text::number(it.objective);
    t += "  best feasible ";
    t += std::isfinite(r_.best_objective) ? progress_text::number(r_.best_objective) : std::string("-");
    t += "  (";
    t += std::to_string(r_.evaluations);
    t += " evaluations, ";
    t += progress_text::duration(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
    t += ')';
    progress_->update(t, max_iter_ > 0 ? static_cast<double>(it.iter) / max_iter_ : 1.0);
  }

  const GainProblem& p_;
  OptimiseResult& r_;
  int max_iter_;
  Progress* progress_;
  std::chrono::steady_clock::time_point t0_;
  TuneEval value_eval_, grad_eval_;
  std::vector<double> value_x_, grad_x_, last_value_x_;
  bool have_value_ = false, have_grad_ = false;
  bool log_ = false;
};
}  // namespace

int IpoptFinal::worst_gain() const {
  if (lagrangian_gradient.empty()) return -1;
  const auto it = std::max_element(lagrangian_gradient.begin(), lagrangian_gradient.end(),
                                   [](double a, double b) { return std::abs(a) < std::abs(b); });
  return static_cast<int>(it - lagrangian_gradient.begin());
}

std::string TuneOptions::validate() const {
  if (max_iterations < 0) return "max_iterations must be >= 0";
  if (!(tol > 0)) return "tol must be > 0";
  if (!(fd_step > 0 && fd_step < 0.1)) return "fd_step must be in (0, 0.1)";
  if (const std::string m = level_options.validate(); !m.empty()) return m;
  return "";
}

OptimiseResult optimise(const GainProblem& p, const TuneOptions& opt, Progress* progress) {
  OptimiseResult r;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  // DEPENDENCIES.md pitfalls 2 and 3: no ipopt.opt from the working directory, and an
  // option Ipopt does not know is a soft failure, so every call is checked.
  struct Opt {
    const char* name;
    int kind;  // 0 string, 1 integer, 2 number
    std::string s;
    double v;
  };
  const std::vector<Opt> opts = {
      {"option_file_name", 0, "", 0},
      {"hessian_approximation", 0, "limited-memory", 0},
      {"sb", 0, "yes", 0},
      {"print_level", 1, "", double(opt.print_level)},
      {"max_iter", 1, "", double(opt.max_iterations)},
      {"tol", 2, "", opt.tol},
      {"constr_viol_tol", 2, "", kConstraintTol},
  };
  for (const Opt& o : opts) {
    bool ok = false;
    if (o.kind == 0) ok = app->Options()->SetStringValue(o.name, o.s);
    if (o.kind == 1) ok = app->Options()->SetIntegerValue(o.name, static_cast<Index>(o.v));
    if (o.kind == 2) ok = app->Options()->SetNumericValue(o.name, o.v);
    if (!ok) {
      r.status = static_cast<int>(Ipopt::Invalid_Option);
      r.message = std::string("Ipopt rejected the option ") + o.name;
      return r;
    }
  }
  const Ipopt::ApplicationReturnStatus init = app->Initialize();
  if (init != Ipopt::Solve_Succeeded) {
    r.status = static_cast<int>(init);
    r.message = "Ipopt failed to initialise";
    return r;
  }
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = new GainNlp(p, r, opt.max_iterations, progress);
  r.status = static_cast<int>(app->OptimizeTNLP(nlp));
  if (Ipopt::IsValid(app->Statistics())) r.iterations = app->Statistics()->IterationCount();
  if (r.k.empty()) r.k = p.initial_free();
  return r;
}

}  // namespace vff
