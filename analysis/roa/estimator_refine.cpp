// Step 3 of the c* search (estimator_search.cpp): from a violating candidate, one Ipopt
// solve of
//   min E(g)  s.t.  h(g) ≤ −margin,  E(g) ≥ e_min,
// with h = D/(2E·mean(K_e)) (D<=0), 1 − |ê_R|² (|eR|>1), or depth_i − z_min of the feature
// i that is shallowest at the start (feature_behind_camera); g = (p, R_c exp(hat(w))) with
// x = (p, w) ∈ R⁶ around the candidate's rotation R_c. Gradients are exact, by forward-mode
// AD (Eigen::AutoDiffScalar, 6 directions) through estimate_error and the exact derivative
// of the least-squares solve (linalg/lsq.hpp); the Hessian is Ipopt's limited-memory
// approximation. The margin makes the returned point violate strictly; it is re-evaluated
// in double and kept only if it does (`verified`).
//
// Why D is divided by 2E (≈ |e_e|² near I, so h → 1 there): D itself vanishes quadratically
// at g = I, where "D ≤ −margin" is violated by only the margin, and with h = D/mean(K_e)
// every D solve on paper_fig4 drifted towards I and stopped infeasible.
// A rank drop has no smooth constraint function at its threshold and is not refined: next
// to one, J† grows without bound and |ê_R| > 1 or D ≤ 0 are found by the rays anyway.
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <chrono>
#include <limits>
#include <stdexcept>

#include "roa/estimator_eval.hpp"
#include "common/ipopt_status.hpp"

namespace vff::roa::est {

using Ipopt::Index;
using Ipopt::Number;

namespace {

/// min E(g(x)) s.t. E(g(x)) ≥ e_min, h(g(x)) ≤ −margin, x = (p, w), g = (p, R_c exp(hat(w))).
class ConditionNlp : public Ipopt::TNLP {
 public:
  ConditionNlp(const Context& c, int condition, int feature, const Pose<double>& start, const EstimatorRoaOptions& o)
      : c_(c), cond_(condition), feature_(feature), R_ref_(start.R), opt_(o) {
    x0_.head<3>() = start.p;
    x0_.tail<3>().setZero();
    x_final_ = x0_;
  }
  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = 6;
    m = 2;
    nnz_jac = 12;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    for (int i = 0; i < 3; ++i) {
      xl[i] = x0_(i) - 10.0;  // [m]: far beyond any level of interest
      xu[i] = x0_(i) + 10.0;
      xl[3 + i] = -kPi;       // R_c exp(hat(w)) covers SO(3) with |w_i| ≤ π
      xu[3 + i] = kPi;
    }
    gl[0] = opt_.e_min;
    gu[0] = 2e19;
    gl[1] = -2e19;
    gu[1] = -opt_.margin;
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (int i = 0; i < 6; ++i) x[i] = x0_(i);
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    if (!update(x)) return false;
    f = d_.E;
    return true;
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    if (!update(x)) return false;
    for (int i = 0; i < 6; ++i) g[i] = d_.dE(i);
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    if (!update(x)) return false;
    g[0] = d_.E;
    g[1] = h_;
    return true;
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* v) override {
    if (!v) {
      for (int r = 0; r < 2; ++r)
        for (int j = 0; j < 6; ++j) {
          iRow[6 * r + j] = r;
          jCol[6 * r + j] = j;
        }
      return true;
    }
    if (!update(x)) return false;
    for (int j = 0; j < 6; ++j) {
      v[j] = d_.dE(j);
      v[6 + j] = dh_(j);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    for (int i = 0; i < 6; ++i) x_final_(i) = x[i];
  }
  Pose<double> final_pose() const { return pose_of_x_double(R_ref_, x_final_); }
  /// The constraint function h at a double point (same formula as in the solve).
  double h_of(const EstimatorDerivatives& d) const {
    switch (cond_) {
      case 0: return d.D / (c_.k_scale * 2.0 * d.E);
      case 1: return 1.0 - d.eR2;
      default: return d.depth[feature_] - c_.z_min;
    }
  }
  Vec6d dh_of(const EstimatorDerivatives& d) const {
    switch (cond_) {
      case 0: return (d.dD - d.D / d.E * d.dE) / (c_.k_scale * 2.0 * d.E);
      case 1: return -d.deR2;
      default: return d.ddepth[feature_];
    }
  }
  Vec6d x_final() const { return x_final_; }
  const Mat3d& R_ref() const { return R_ref_; }

 private:
  bool update(const Number* x) {
    Vec6d xv;
    for (int i = 0; i < 6; ++i) xv(i) = x[i];
    if (have_ && xv == x_) return ok_;
    have_ = true;
    x_ = xv;
    d_ = derivatives_at(c_, R_ref_, xv);
    ok_ = d_.ok;
    if (ok_) {
      h_ = h_of(d_);
      dh_ = dh_of(d_);
      ok_ = std::isfinite(h_) && dh_.allFinite();
    }
    return ok_;
  }
  const Context& c_;
  int cond_, feature_;
  Mat3d R_ref_;
  const EstimatorRoaOptions& opt_;
  Vec6d x0_, x_final_;
  bool have_ = false, ok_ = false;
  Vec6d x_ = Vec6d::Zero();
  EstimatorDerivatives d_;
  double h_ = 0;
  Vec6d dh_ = Vec6d::Zero();
};

}  // namespace

IpoptSolveRecord refine(const Context& c, int cond, const Candidate& start, const EstimatorRoaOptions& opt,
                        Search& S, ConditionMinimum& best) {
  const auto t0 = std::chrono::steady_clock::now();
  IpoptSolveRecord rec;
  rec.condition = condition_name(static_cast<EstimatorCondition>(cond));
  rec.E_start = start.E;
  const EstimatorPoint p0 = point_at(c, start.g);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  // An ipopt.opt in the working directory would silently change every run (DEPENDENCIES.md pitfall 2);
  // an unknown option is only a soft failure there (pitfall 3), so every call is checked.
  const Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
  const std::pair<const char*, bool> settings[] = {
      {"option_file_name", o->SetStringValue("option_file_name", "")},
      {"print_level", o->SetIntegerValue("print_level", 0)},
      {"sb", o->SetStringValue("sb", "yes")},
      {"hessian_approximation", o->SetStringValue("hessian_approximation", "limited-memory")},
      {"tol", o->SetNumericValue("tol", opt.ipopt_tol)},
      // A returned point must violate by at least margin/10 even at the feasibility tolerance.
      {"constr_viol_tol", o->SetNumericValue("constr_viol_tol", 0.1 * opt.margin)},
      // Bounds are not relaxed: h ≤ −margin must hold at the returned point, not h ≤ −margin + 1e-8.
      {"bound_relax_factor", o->SetNumericValue("bound_relax_factor", 0.0)},
      {"max_iter", o->SetIntegerValue("max_iter", opt.ipopt_max_iter)},
      // With the default 6 pairs the quasi-Newton model of this 6-variable problem never
      // sees its full curvature: every D<=0 and |eR|>1 solve on paper_fig4 stopped at
      // max_iter; with 20 all converge in 12-150 iterations.
      {"limited_memory_max_history", o->SetIntegerValue("limited_memory_max_history", 20)},
      // The quasi-Newton terms in the factored KKT matrix instead of Sherman-Morrison's two
      // backsolves per stored pair: MUMPS 5.5 walks its whole structure on every call
      // (dmumps_compute_memory_save, ~40 µs), which made 40 backsolves per iteration of this
      // 8×8 system cost 2.7 ms; with the extended system 1 ms (paper_fig4's c*: 1.45 -> 0.78 s,
      // the same c*, some refinements end at other minima).
      {"limited_memory_aug_solver", o->SetStringValue("limited_memory_aug_solver", "extended")},
  };
  for (const auto& [name, ok] : settings)
    if (!ok) throw std::runtime_error(std::string("estimator: Ipopt rejected the option ") + name);
  if (app->Initialize() != Ipopt::Solve_Succeeded) throw std::runtime_error("estimator: Ipopt failed to initialise");
  auto* nlp_raw = new ConditionNlp(c, cond, p0.shallowest_feature, start.g, opt);
  Ipopt::SmartPtr<Ipopt::TNLP> nlp = nlp_raw;
  rec.status = static_cast<int>(app->OptimizeTNLP(nlp));
  rec.status_name = vff::ipopt_status_name(rec.status);
  if (Ipopt::IsValid(app->Statistics())) rec.iterations = app->Statistics()->IterationCount();
  const Pose<double> g = nlp_raw->final_pose();
  const EstimatorDerivatives d = derivatives_at(c, nlp_raw->R_ref(), nlp_raw->x_final());
  rec.h_end = d.ok ? nlp_raw->h_of(d) : std::numeric_limits<double>::quiet_NaN();
  const EstimatorPoint p = S.eval(g);
  rec.g_end = g;
  rec.E_end = p.E;
  rec.verified = p.violated[cond];
  rec.improved = rec.verified && lower_minimum(best, p.E, g, "ipopt");
  rec.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rec;
}

}  // namespace vff::roa::est
