// The certified estimator level c* of MODEL.md §9: sampling, ray bisection, Ipopt
// refinement with exact AD gradients; the estimator-only dynamics. See estimator.hpp.
#include "roa/estimator.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/AutoDiff>

#include "closed_loop/closed_loop.hpp"
#include "closed_loop/simulate.hpp"
#include "scenario/format.hpp"
#include "common/ipopt_status.hpp"

namespace vff::roa {

namespace {

using AD6 = Eigen::AutoDiffScalar<Vec6d>;
const double kPi = std::acos(-1.0);
constexpr int kSmoothConditions = 3;  // D<=0, |eR|>1, feature_behind_camera

/// What every evaluation needs, built once per model.
struct Context {
  const Model& m;
  Pose<double> g_co;          ///< true target in the camera frame
  VecImg<double> f_meas;      ///< measured image f(g_co)
  Vec6d u_gain;               ///< ±K_e (sign of the flip_u_e fault included)
  double k_scale = 1;         ///< mean |K_e|: D / k_scale is O(E)
  double z_min = 1e-3;        ///< [m]
  double min_depth_true = 0;  ///< [m]
  int features = 0;
};

Context make_context(const Model& m) {
  const auto& s_true = m.plant.target.features;
  const auto& s_ctrl = m.ctrl.features;
  if (s_ctrl.size() != s_true.size())
    throw std::invalid_argument("estimator: controller has " + std::to_string(s_ctrl.size()) +
                                " features, the target " + std::to_string(s_true.size()));
  if (s_true.size() < 3)
    throw std::invalid_argument("estimator: need at least 3 features, got " + std::to_string(s_true.size()));
  Context c{m, m.g_co(), {}, {}, 1, m.plant.camera.z_min, 0, static_cast<int>(s_true.size())};
  c.min_depth_true = project_features(m.plant.camera, s_true, c.g_co, c.f_meas);
  const double sign = m.ctrl.fault == Fault::flip_u_e ? -1.0 : 1.0;
  c.u_gain = sign * m.ctrl.gains.K_e;
  c.k_scale = m.ctrl.gains.K_e.cwiseAbs().mean();
  if (!(c.k_scale > 0)) throw std::invalid_argument("estimator: controller.K_e must be > 0");
  return c;
}

/// The §9 functions of g_ee on double or AD6.
template <class S> struct Values {
  S E, D, eR2;
  std::array<S, kMaxFeatures> depth;
  Vec6<S> e, e_hat;
  LsqInfo info;
};

template <class S> Values<S> evaluate(const Context& c, const Pose<S>& g_ee) {
  Values<S> v;
  const Pose<S> gbar_co = c.g_co.template cast<S>() * g_ee.inverse();
  estimate_error<S>(c.m.ctrl, gbar_co, c.f_meas, v.e_hat, &v.info);
  v.e = err(g_ee);
  v.E = energy(g_ee);
  v.D = S(0);
  for (int i = 0; i < 6; ++i) v.D += v.e(i) * S(c.u_gain(i)) * v.e_hat(i);
  v.eR2 = v.e_hat.template tail<3>().squaredNorm();
  for (int i = 0; i < c.features; ++i) v.depth[i] = gbar_co.act(Vec3<S>(c.m.ctrl.features[i].template cast<S>()))(2);
  return v;
}

bool finite_pose(const Pose<double>& g) { return g.p.allFinite() && g.R.allFinite(); }

EstimatorPoint point_at(const Context& c, const Pose<double>& g_ee) {
  const Values<double> v = evaluate<double>(c, g_ee);
  EstimatorPoint p;
  p.E = v.E;
  p.D = v.D;
  p.eR_norm = std::sqrt(v.eR2);
  p.min_depth_est = std::numeric_limits<double>::infinity();
  for (int i = 0; i < c.features; ++i)
    if (v.depth[i] < p.min_depth_est) {
      p.min_depth_est = v.depth[i];
      p.shallowest_feature = i;
    }
  p.min_depth_true = c.min_depth_true;
  p.image_rank = v.info.rank;
  p.image_sigma_ratio = v.info.sigma_ratio;
  p.rank_ok = v.info.full_rank();
  p.e_e = v.e;
  p.e_hat_e = v.e_hat;
  p.violated[0] = !(p.D > 0);
  p.violated[1] = !(v.eR2 <= 1.0);
  p.violated[2] = !(p.min_depth_est > c.z_min);
  p.violated[3] = !p.rank_ok;
  return p;
}

/// g(x) = (p, R_ref exp(hat(w))) with x = (p, w) seeded as the 6 AD directions.
Pose<AD6> pose_of_x(const Mat3d& R_ref, const Vec6d& x) {
  Vec3<AD6> p, w;
  for (int i = 0; i < 3; ++i) {
    p(i) = AD6(x(i), 6, i);
    w(i) = AD6(x(3 + i), 6, 3 + i);
  }
  Pose<AD6> g;
  g.p = p;
  Mat3<AD6> Rr;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Rr(i, j) = AD6(R_ref(i, j));
  g.R = Rr * exp_so3<AD6>(w);
  return g;
}

Pose<double> pose_of_x_double(const Mat3d& R_ref, const Vec6d& x) {
  Pose<double> g;
  g.p = x.head<3>();
  g.R = R_ref * exp_so3<double>(Vec3d(x.tail<3>()));
  return g;
}

EstimatorDerivatives derivatives_at(const Context& c, const Mat3d& R_ref, const Vec6d& x) {
  EstimatorDerivatives d;
  const Values<AD6> v = evaluate<AD6>(c, pose_of_x(R_ref, x));
  d.E = v.E.value();
  d.D = v.D.value();
  d.eR2 = v.eR2.value();
  d.dE = v.E.derivatives();
  d.dD = v.D.derivatives();
  d.deR2 = v.eR2.derivatives();
  d.depth.resize(c.features);
  d.ddepth.resize(c.features);
  bool finite = std::isfinite(d.E) && std::isfinite(d.D) && std::isfinite(d.eR2) && d.dE.allFinite() &&
                d.dD.allFinite() && d.deR2.allFinite();
  for (int i = 0; i < c.features; ++i) {
    d.depth[i] = v.depth[i].value();
    d.ddepth[i] = v.depth[i].derivatives();
    finite = finite && std::isfinite(d.depth[i]) && d.ddepth[i].allFinite();
  }
  d.ok = finite && v.info.full_rank();
  return d;
}

// ---- the design ------------------------------------------------------------------------

double radical_inverse(std::uint64_t i, std::uint64_t base) {
  double f = 1.0, r = 0.0;
  while (i > 0) {
    f /= static_cast<double>(base);
    r += f * static_cast<double>(i % base);
    i /= base;
  }
  return r;
}

/// Sample k (0-based) of the shifted 6-D Halton design as a pose: position uniform in the
/// cube, rotation Haar-uniform by Shoemake's map.
Pose<double> design_pose(std::uint64_t k, const std::array<double, 6>& shift, double p_box) {
  static constexpr std::uint64_t kBases[6] = {2, 3, 5, 7, 11, 13};
  double u[6];
  for (int d = 0; d < 6; ++d) {
    u[d] = radical_inverse(k + 1, kBases[d]) + shift[d];
    if (u[d] >= 1.0) u[d] -= 1.0;
  }
  Pose<double> g;
  for (int i = 0; i < 3; ++i) g.p(i) = p_box * (2.0 * u[i] - 1.0);
  const double a = std::sqrt(1.0 - u[3]), b = std::sqrt(u[3]);
  const Vec4<double> q(b * std::cos(2 * kPi * u[5]), a * std::sin(2 * kPi * u[4]), a * std::cos(2 * kPi * u[4]),
                       b * std::sin(2 * kPi * u[5]));
  g.R = R_from_quat<double>(q);
  return g;
}

// ---- candidates ------------------------------------------------------------------------

struct Candidate {
  double E;
  Pose<double> g;
  std::string source;
};

/// Collects every evaluation: counts, E values (for "none below c*"), per-condition minima.
struct Search {
  Search(const Context& ctx, double e) : c(ctx), e_min(e) {}
  const Context& c;
  double e_min;
  long evaluations = 0;
  std::vector<double> energies;
  std::array<long, kEstimatorConditions> violating{};
  std::array<std::vector<Candidate>, kEstimatorConditions> candidates;

  /// Evaluates g; a point with E < e_min counts as g = I (violates nothing).
  EstimatorPoint eval(const Pose<double>& g) {
    EstimatorPoint p = point_at(c, g);
    ++evaluations;
    energies.push_back(p.E);
    if (!(p.E >= e_min)) p.violated.fill(false);
    for (int k = 0; k < kEstimatorConditions; ++k)
      if (p.violated[k]) ++violating[k];
    return p;
  }
};

Pose<double> ray_pose(const Pose<double>& end, const Vec3d& r_end, double s) {
  Pose<double> g;
  g.p = s * end.p;
  g.R = exp_so3<double>(Vec3d(s * r_end));
  return g;
}

/// Scans the ray from I to `end` and bisects, for each condition, its first violating
/// interval; adds the violating end of each bisection as a candidate of that condition.
void search_ray(Search& S, const Pose<double>& end, const EstimatorRoaOptions& opt) {
  const Vec3d r_end = log_so3<double>(end.R);
  std::vector<double> s_grid;
  const int K = opt.ray_steps, G = opt.ray_steps / 2;
  for (int j = G; j >= 1; --j) s_grid.push_back((1.0 / K) * std::pow(10.0, -3.0 * j / G));
  for (int k = 1; k <= K; ++k) s_grid.push_back(static_cast<double>(k) / K);
  std::array<int, kEstimatorConditions> first;
  first.fill(-1);
  for (size_t i = 0; i < s_grid.size(); ++i) {
    const EstimatorPoint p = S.eval(ray_pose(end, r_end, s_grid[i]));
    for (int k = 0; k < kEstimatorConditions; ++k)
      if (p.violated[k] && first[k] < 0) first[k] = static_cast<int>(i);
    if (std::all_of(first.begin(), first.end(), [](int f) { return f >= 0; })) break;
  }
  for (int k = 0; k < kEstimatorConditions; ++k) {
    if (first[k] < 0) continue;
    double lo = first[k] == 0 ? 0.0 : s_grid[first[k] - 1], hi = s_grid[first[k]];
    for (int it = 0; it < opt.bisection_iters; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (!(mid > lo && mid < hi)) break;
      if (S.eval(ray_pose(end, r_end, mid)).violated[k]) hi = mid;
      else lo = mid;
    }
    const Pose<double> g = ray_pose(end, r_end, hi);
    S.candidates[k].push_back({energy(g), g, "ray"});
  }
}

/// The lowest-E candidates that are pairwise at least `min_dist` apart.
std::vector<Candidate> distinct_lowest(std::vector<Candidate> v, int count, double min_dist) {
  std::stable_sort(v.begin(), v.end(), [](const Candidate& a, const Candidate& b) { return a.E < b.E; });
  std::vector<Candidate> out;
  for (const Candidate& c : v) {
    if (static_cast<int>(out.size()) >= count) break;
    bool far = true;
    for (const Candidate& o : out) far = far && pose_distance(c.g, o.g) > min_dist;
    if (far) out.push_back(c);
  }
  return out;
}

// ---- Ipopt refinement ------------------------------------------------------------------

using Ipopt::Index;
using Ipopt::Number;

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

/// One refinement solve from `start`; the verified point, if any, goes to `best`.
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
  if (rec.verified && p.E < best.E) {
    rec.improved = true;
    best.found = true;
    best.E = p.E;
    best.g_ee = g;
    best.source = "ipopt";
  }
  rec.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rec;
}

nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

nlohmann::json vec_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(num(v(i)));
  return a;
}

nlohmann::json point_json(const EstimatorPoint& p) {
  return {{"E", num(p.E)},
          {"D", num(p.D)},
          {"eR_norm", num(p.eR_norm)},
          {"min_depth_estimated_m", num(p.min_depth_est)},
          {"min_depth_true_m", num(p.min_depth_true)},
          {"image_rank", p.image_rank},
          {"image_sigma_ratio", num(p.image_sigma_ratio)},
          {"image_rank_ok", p.rank_ok},
          {"e_e", vec_json(p.e_e)},
          {"e_hat_e", vec_json(p.e_hat_e)},
          {"violated", p.violated_names()}};
}

nlohmann::json pose_json(const Pose<double>& g) {
  const Vec3d r = log_so3<double>(g.R);
  return {{"p", vec_json(g.p)},
          {"rotation_vector", vec_json(r)},
          {"theta", r.norm()},
          {"quaternion_wxyz", vec_json(quat_from_R<double>(g.R))}};
}

}  // namespace

double pose_distance(const Pose<double>& a, const Pose<double>& b) {
  return (a.p - b.p).norm() + log_so3<double>(Mat3d(a.R.transpose() * b.R)).norm();
}

const char* condition_name(EstimatorCondition c) {
  switch (c) {
    case EstimatorCondition::D_nonpositive: return "D<=0";
    case EstimatorCondition::eR_outside_domain: return "|eR|>1";
    case EstimatorCondition::feature_behind_camera: return "feature_behind_camera";
    case EstimatorCondition::image_jacobian_rank_drop: return "image_jacobian_rank_drop";
  }
  return "unknown";
}

std::vector<std::string> EstimatorPoint::violated_names() const {
  std::vector<std::string> v;
  for (int k = 0; k < kEstimatorConditions; ++k)
    if (violated[k]) v.push_back(condition_name(static_cast<EstimatorCondition>(k)));
  return v;
}

EstimatorPoint estimator_point(const Model& m, const Pose<double>& g_ee) {
  if (!finite_pose(g_ee)) throw std::invalid_argument("estimator_point: g_ee is not finite");
  return point_at(make_context(m), g_ee);
}

EstimatorDerivatives estimator_derivatives(const Model& m, const Mat3d& R_ref, const Vec6d& x) {
  if (!x.allFinite() || !R_ref.allFinite()) throw std::invalid_argument("estimator_derivatives: x or R_ref is not finite");
  return derivatives_at(make_context(m), R_ref, x);
}

LevelDerivative level_derivative(const Model& m, const Pose<double>& g_min) {
  if (!finite_pose(g_min)) throw std::invalid_argument("level_derivative: g_min is not finite");
  const Context c = make_context(m);
  // h = D/(2 E k_s), D = Σ_i u_i e_i ê_i with u = ±K_e, k_s = mean|K_e|: at the solve's
  // KKT point ∇E + μ∇h = 0 (μ ≥ 0), and the optimal level moves with K_e as μ ∂h/∂K_e.
  const EstimatorDerivatives d = derivatives_at(c, g_min.R, Vec6d(g_min.p(0), g_min.p(1), g_min.p(2), 0, 0, 0));
  const Values<double> v = evaluate<double>(c, g_min);
  const double ks = c.k_scale, den = 2.0 * d.E * ks;
  const Vec6d dh = (d.dD - d.D / d.E * d.dE) / den;
  LevelDerivative L;
  L.multiplier = -d.dE.dot(dh) / dh.squaredNorm();
  L.kkt_residual = (d.dE + L.multiplier * dh).norm() / d.dE.norm();
  const double sign = m.ctrl.fault == Fault::flip_u_e ? -1.0 : 1.0;
  const Vec6d& K = m.ctrl.gains.K_e;
  for (int i = 0; i < 6; ++i) {
    const double K_sign = K(i) > 0 ? 1.0 : (K(i) < 0 ? -1.0 : 0.0);
    const double dh_dK = sign * v.e(i) * v.e_hat(i) / den - d.D / (den * ks) * K_sign / 6.0;
    L.dE_dK_e(i) = L.multiplier * dh_dK;
  }
  return L;
}

TrackedMinimum track_minimum(const Model& m, EstimatorCondition cond, const Pose<double>& start,
                             const EstimatorRoaOptions& opt) {
  if (const std::string msg = opt.validate(); !msg.empty()) throw std::invalid_argument(msg);
  const int q = static_cast<int>(cond);
  if (q >= kSmoothConditions) throw std::invalid_argument("track_minimum: image_jacobian_rank_drop has no smooth minimum");
  if (!finite_pose(start)) throw std::invalid_argument("track_minimum: the start is not finite");
  const Context c = make_context(m);
  Search S(c, opt.e_min);
  ConditionMinimum best;
  TrackedMinimum T;
  T.solve = refine(c, q, {energy(start), start, "start"}, opt, S, best);
  if (!best.found) return T;
  T.ok = true;
  T.E = best.E;
  T.g_ee = best.g_ee;
  if (cond != EstimatorCondition::D_nonpositive) return T;  // E, |ê_R| and the depths do not depend on K_e
  const LevelDerivative d = level_derivative(m, best.g_ee);
  T.dE_dK_e = d.dE_dK_e;
  T.multiplier = d.multiplier;
  T.kkt_residual = d.kkt_residual;
  return T;
}

std::string EstimatorRoaOptions::validate() const {
  auto bad = [](const std::string& field, double v, const std::string& req) {
    return "estimator options: " + field + ": must be " + req + ", got " + sig(v, 17);
  };
  if (samples < 1) return bad("samples", samples, ">= 1");
  if (!(p_box > 0) || !std::isfinite(p_box)) return bad("p_box", p_box, "> 0 and finite");
  if (ray_steps != 0 && ray_steps < 2) return bad("ray_steps", ray_steps, "0 or >= 2");
  if (bisection_iters < 1) return bad("bisection_iters", bisection_iters, ">= 1");
  if (refine_per_condition < 0) return bad("refine_per_condition", refine_per_condition, ">= 0");
  if (!(e_min > 0) || !std::isfinite(e_min)) return bad("e_min", e_min, "> 0 and finite");
  if (!(margin > 0) || !std::isfinite(margin)) return bad("margin", margin, "> 0 and finite");
  if (!(ipopt_tol > 0) || !std::isfinite(ipopt_tol)) return bad("ipopt_tol", ipopt_tol, "> 0 and finite");
  if (ipopt_max_iter < 1) return bad("ipopt_max_iter", ipopt_max_iter, ">= 1");
  return "";
}

EstimatorRoa estimate_c_star(const Model& m, const EstimatorRoaOptions& opt) {
  if (const std::string msg = opt.validate(); !msg.empty()) throw std::invalid_argument(msg);
  const auto t0 = std::chrono::steady_clock::now();
  const Context c = make_context(m);
  EstimatorRoa R;
  R.options = opt;
  R.min_depth_true = c.min_depth_true;
  for (int k = 0; k < kEstimatorConditions; ++k)
    R.per_condition[k].condition = condition_name(static_cast<EstimatorCondition>(k));
  auto finish = [&]() {
    R.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return R;
  };

  if (!(c.min_depth_true > c.z_min)) {
    R.outcome = EstimatorRoaOutcome::true_feature_behind_camera;
    R.c_star = 0;
    R.c_effective = 0;
    R.binding = condition_name(EstimatorCondition::feature_behind_camera);
    R.message = "a true feature is at depth " + sig(c.min_depth_true) + " m <= z_min = " + sig(c.z_min) + " m";
    R.statement = "The certified set is empty: the true target is not in front of the camera.";
    return finish();
  }

  Search S(c, opt.e_min);
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::array<double, 6> shift;
  for (double& s : shift) s = unit(rng);
  for (int k = 0; k < opt.samples; ++k) {
    const Pose<double> g = design_pose(static_cast<std::uint64_t>(k), shift, opt.p_box);
    const EstimatorPoint p = S.eval(g);
    for (int q = 0; q < kEstimatorConditions; ++q)
      if (p.violated[q]) S.candidates[q].push_back({p.E, g, "sample"});
    if (opt.ray_steps > 0) {
      search_ray(S, g, opt);
      ++R.rays;
    }
  }
  R.samples = opt.samples;

  for (int q = 0; q < kEstimatorConditions; ++q) {
    ConditionMinimum& cm = R.per_condition[q];
    for (const Candidate& cand : S.candidates[q])
      if (cand.E < cm.E) {
        cm.found = true;
        cm.E = cand.E;
        cm.g_ee = cand.g;
        cm.source = cand.source;
      }
  }
  // Refinement of the smooth conditions, from distinct low-E candidates of each.
  for (int q = 0; q < kSmoothConditions; ++q)
    for (const Candidate& start : distinct_lowest(S.candidates[q], opt.refine_per_condition, kDistinctMinima))
      R.solves.push_back(refine(c, q, start, opt, S, R.per_condition[q]));

  int best = -1;
  for (int q = 0; q < kEstimatorConditions; ++q) {
    ConditionMinimum& cm = R.per_condition[q];
    cm.violating_points = S.violating[q];
    if (!cm.found) continue;
    cm.point = point_at(c, cm.g_ee);
    cm.rotation_vector = log_so3<double>(cm.g_ee.R);
    cm.theta = cm.rotation_vector.norm();
    if (best < 0 || cm.E < R.per_condition[best].E) best = q;
  }
  R.evaluations = S.evaluations;
  const long n_eval = R.evaluations;
  const std::string counts = std::to_string(n_eval) + " evaluations: " + std::to_string(R.samples) +
                             " design samples, the points of their " + std::to_string(R.rays) +
                             " rays and bisections, and the end points of " + std::to_string(R.solves.size()) +
                             " Ipopt solves";
  if (best < 0) {
    R.outcome = EstimatorRoaOutcome::no_violation_found;
    double e_max = 0;
    for (double e : S.energies)
      if (std::isfinite(e)) e_max = std::max(e_max, e);
    R.evaluations_below = n_eval;
    R.c_effective = R.c_analytic;
    R.message = "no violation found up to E = " + sig(e_max);
    R.statement = "No violating point was found in " + counts + " (E up to " + sig(e_max) +
                  "): c* is not bounded from above by this search, and nothing is proven; the effective level "
                  "is the analytic (11) bound 1, as far as the sampled evidence goes.";
    return finish();
  }
  const ConditionMinimum& b = R.per_condition[best];
  R.outcome = EstimatorRoaOutcome::violation_found;
  R.c_star = b.E;
  R.binding = b.condition;
  R.g_min = b.g_ee;
  R.rotation_vector_min = b.rotation_vector;
  R.theta_min = b.theta;
  R.point_min = b.point;
  R.c_effective = std::min(R.c_star, R.c_analytic);
  R.evaluations_below = static_cast<long>(
      std::count_if(S.energies.begin(), S.energies.end(), [&](double e) { return e >= opt.e_min && e < R.c_star; }));
  R.message = "c* <= " + sig(R.c_star, 10) + " (" + R.binding + ")";
  R.statement = "c* = " + sig(R.c_star, 10) + " is an UPPER bound on the true c*: a point violating " + R.binding +
                " was found at that level (re-evaluated in double, source: " + b.source +
                "). Below it, none of the " + std::to_string(R.evaluations_below) +
                " evaluated points with e_min <= E < c* violated a condition (of " + counts +
                "); that is sampled evidence, not a proof. Effective level min(c*, 1) = " + sig(R.c_effective, 10) +
                ".";
  return finish();
}

std::string EstimatorRoa::brief() const {
  std::ostringstream os;
  if (outcome == EstimatorRoaOutcome::violation_found)
    os << "estimator c* <= " << sig(c_star, 8) << " (" << binding << ", theta = " << sig(theta_min, 4)
       << " rad), effective level " << sig(c_effective, 8);
  else
    os << "estimator c*: " << message << ", effective level " << sig(c_effective, 8);
  os << "; " << samples << " samples, " << solves.size() << " Ipopt solves, " << sig(wall_time_s, 3) << " s";
  return os.str();
}

std::string EstimatorRoa::full() const {
  std::ostringstream os;
  os << brief() << "\n";
  for (const ConditionMinimum& cm : per_condition) {
    os << "  " << cm.condition << ": ";
    if (cm.found)
      os << "min E = " << sig(cm.E, 10) << " at p = (" << sig(cm.g_ee.p(0)) << ", " << sig(cm.g_ee.p(1)) << ", "
         << sig(cm.g_ee.p(2)) << ") m, theta = " << sig(cm.theta, 6) << " rad [" << cm.source << "], "
         << cm.violating_points << " violating points\n";
    else
      os << "no violation found\n";
  }
  std::map<std::string, int> st;
  for (const IpoptSolveRecord& s : solves) ++st[s.status_name];
  os << "  Ipopt:";
  for (const auto& [k, v] : st) os << " " << k << " x" << v;
  for (const IpoptSolveRecord& s : solves)
    os << "\n    " << s.condition << ": " << s.status_name << ", " << s.iterations << " iterations, E " << sig(s.E_start)
       << " -> " << sig(s.E_end, 10) << (s.verified ? " (violates)" : " (does not violate)") << ", "
       << sig(s.wall_time_s, 3) << " s";
  os << "\n  " << statement << "\n";
  return os.str();
}

nlohmann::json to_json(const EstimatorRoa& r) {
  nlohmann::json J;
  J["schema"] = "vff.roa_estimator/1";
  J["outcome"] = r.outcome == EstimatorRoaOutcome::violation_found      ? "violation_found"
                 : r.outcome == EstimatorRoaOutcome::no_violation_found ? "no_violation_found"
                                                                         : "true_feature_behind_camera";
  J["message"] = r.message;
  J["c_star"] = num(r.c_star);
  J["c_star_is"] = r.outcome == EstimatorRoaOutcome::violation_found      ? "upper_bound"
                    : r.outcome == EstimatorRoaOutcome::no_violation_found ? "not_bounded_by_the_search"
                                                                            : "exact_zero";
  J["binding"] = r.binding;
  if (r.outcome == EstimatorRoaOutcome::violation_found) {
    J["minimiser"] = pose_json(r.g_min);
    J["minimiser"]["point"] = point_json(r.point_min);
  } else {
    J["minimiser"] = nullptr;
  }
  J["per_condition"] = nlohmann::json::array();
  for (const ConditionMinimum& cm : r.per_condition) {
    nlohmann::json c = {{"condition", cm.condition},
                        {"found", cm.found},
                        {"E_min", num(cm.E)},
                        {"violating_points", cm.violating_points}};
    if (cm.found) {
      c["source"] = cm.source;
      c["minimiser"] = pose_json(cm.g_ee);
      c["minimiser"]["point"] = point_json(cm.point);
    }
    J["per_condition"].push_back(c);
  }
  J["c_analytic"] = r.c_analytic;
  J["c_analytic_reason"] = "(11): E(g_ee) < 1 => phi(R_ee) < 1 => |theta_ee| < pi/2";
  J["c_effective"] = num(r.c_effective);
  J["min_depth_true_m"] = num(r.min_depth_true);
  J["samples"] = r.samples;
  J["rays"] = r.rays;
  J["evaluations"] = r.evaluations;
  J["evaluations_below_c_star"] = r.evaluations_below;
  nlohmann::json solves = nlohmann::json::array();
  std::map<std::string, int> st;
  for (const IpoptSolveRecord& s : r.solves) {
    ++st[s.status_name];
    solves.push_back({{"condition", s.condition},
                      {"status", s.status},
                      {"status_name", s.status_name},
                      {"iterations", s.iterations},
                      {"E_start", num(s.E_start)},
                      {"E_end", num(s.E_end)},
                      {"h_end", num(s.h_end)},
                      {"g_end", pose_json(s.g_end)},
                      {"verified", s.verified},
                      {"improved", s.improved},
                      {"wall_time_s", s.wall_time_s}});
  }
  J["ipopt"] = {{"solves", r.solves.size()}, {"statuses", st}, {"runs", solves}};
  const EstimatorRoaOptions& o = r.options;
  J["options"] = {{"seed", o.seed},
                  {"samples", o.samples},
                  {"p_box_m", o.p_box},
                  {"ray_steps", o.ray_steps},
                  {"bisection_iters", o.bisection_iters},
                  {"refine_per_condition", o.refine_per_condition},
                  {"e_min", o.e_min},
                  {"margin", o.margin},
                  {"ipopt_tol", o.ipopt_tol},
                  {"ipopt_max_iter", o.ipopt_max_iter},
                  {"design", "Halton bases 2,3,5,7,11,13, Cranley-Patterson shift from mt19937_64(seed); "
                             "p uniform in [-p_box, p_box]^3, R Haar-uniform (Shoemake)"}};
  J["wall_time_s"] = r.wall_time_s;
  J["statement"] = r.statement;
  return J;
}

// ---- estimator-only dynamics -------------------------------------------------------------

EstimatorSystem::EstimatorSystem(const Model& m) : model_(m) {
  const Context c = make_context(m);
  g_co_ = c.g_co;
  f_meas_ = c.f_meas;
  sign_ = m.ctrl.fault == Fault::flip_u_e ? -1.0 : 1.0;
}

int EstimatorSystem::num_roots() const { return 2 + static_cast<int>(model_.ctrl.features.size()); }

void EstimatorSystem::root_directions(int* dir) const {
  dir[0] = 0;
  for (int i = 1; i < num_roots(); ++i) dir[i] = -1;  // depths, then the range
}

bool EstimatorSystem::rhs(double, const double* x, int, double* xdot) {
  const Pose<double> gbar = pose_from_state(x);
  Vec6d e_hat;
  LsqInfo info;
  estimate_error<double>(model_.ctrl, gbar, f_meas_, e_hat, &info);
  if (!info.full_rank()) {
    fail_kind_ = "image_jacobian_rank_drop";
    fail_detail_ = "rank " + std::to_string(info.rank) + " < 6";
    return false;
  }
  const Vec6d u_e = sign_ * model_.ctrl.gains.K_e.cwiseProduct(e_hat);
  if (!u_e.allFinite()) {
    fail_kind_ = "non_finite_state";
    fail_detail_ = "u_e is not finite";
    return false;
  }
  const Vec3d pdot = gbar.R * u_e.head<3>();
  for (int i = 0; i < 3; ++i) xdot[i] = pdot(i);
  quaternion_rate(x + 3, Vec3d(u_e.tail<3>()), xdot + 3);
  return true;
}

void EstimatorSystem::roots(double, const double* x, int, double* g) {
  const Pose<double> gbar = pose_from_state(x);
  Vec6d e_hat;
  LsqInfo info;
  estimate_error<double>(model_.ctrl, gbar, f_meas_, e_hat, &info);
  g[0] = info.full_rank() ? 1.0 - e_hat.tail<3>().squaredNorm() : 1.0;
  const double z_min = model_.plant.camera.z_min;
  const auto& s = model_.ctrl.features;
  for (size_t i = 0; i < s.size(); ++i) g[1 + i] = gbar.act(s[i])(2) - z_min;
  g[1 + s.size()] = estimate_range(g_co_) - gbar.p.norm();
}

bool EstimatorSystem::on_roots(double t, double* x, int& mode, const int* found, std::vector<Event>& events) {
  bool terminal = false;
  auto add = [&](const char* kind, bool term) {
    Event e;
    e.t = t;
    e.kind = kind;
    e.terminal = term;
    e.mode_before = e.mode_after = mode;
    terminal = terminal || term;
    events.push_back(e);
    return &events.back();
  };
  const int range_root = num_roots() - 1;
  if (found[range_root]) {
    Event* e = add("estimate_diverged", true);
    e->data["p_bar_co_norm"] = pose_from_state(x).p.norm();
    e->data["range"] = estimate_range(g_co_);
  }
  for (int i = 1; i < range_root; ++i)
    if (found[i]) {
      Event* e = add("feature_behind_camera", true);
      e->data["feature"] = i - 1;
      e->data["which"] = "estimated";
    }
  if (found[0]) add(found[0] < 0 ? "small_angle_domain_left" : "small_angle_domain_reentered", false);
  return terminal;
}

void EstimatorSystem::project(double* x) { normalize_quaternion(x + 3); }

bool EstimatorSystem::state_scales(double* s) const {
  for (int i = 0; i < 7; ++i) s[i] = 1.0;  // metres and a unit quaternion
  return true;
}

std::vector<double> EstimatorSystem::initial_state(const Pose<double>& g_ee0) const {
  std::vector<double> x(7);
  pose_to_state(g_co_ * g_ee0.inverse(), x.data());
  return x;
}

Pose<double> EstimatorSystem::g_ee(const double* x) const { return pose_from_state(x).inverse() * g_co_; }

EstimatorTrajectory simulate_estimator(const Model& m, const Pose<double>& g_ee0, double t_end, double output_dt,
                                       Integrator& integ) {
  if (!(t_end > 0) || !std::isfinite(t_end))
    throw std::invalid_argument("simulate_estimator: t_end must be > 0, got " + sig(t_end, 17));
  if (!(output_dt > 0) || !std::isfinite(output_dt))
    throw std::invalid_argument("simulate_estimator: output_dt must be > 0, got " + sig(output_dt, 17));
  if (!finite_pose(g_ee0)) throw std::invalid_argument("simulate_estimator: g_ee0 is not finite");
  EstimatorSystem sys(m);
  const Context c = make_context(m);
  IntegratorOptions o = integrator_options(m);
  o.t0 = 0;
  o.t_end = t_end;
  o.output_dt = output_dt;
  o.record = true;
  const RunResult run = integ.run(sys, sys.initial_state(g_ee0), 0, o);
  EstimatorTrajectory tr;
  tr.events = run.events;
  tr.stats = run.stats;
  tr.outcome = run.outcome == RunOutcome::finished ? "finished" : "failed:" + run.failure;
  const Trajectory& T = run.traj;
  for (size_t i = 0; i < T.rows(); ++i) {
    const Pose<double> g = sys.g_ee(T.state(i));
    const EstimatorPoint p = point_at(c, g);
    tr.t.push_back(T.t[i]);
    tr.E.push_back(p.E);
    tr.eR_norm.push_back(p.eR_norm);
    tr.D.push_back(p.D);
    tr.g_ee.push_back(g);
  }
  return tr;
}

}  // namespace vff::roa
