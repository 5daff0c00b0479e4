// The c* search of MODEL.md §9 (estimate_c_star):
//  1. Design. `samples` points of a 6-D Halton sequence (bases 2, 3, 5, 7, 11, 13) with a
//     Cranley–Patterson rotation drawn from std::mt19937_64(seed): deterministic for a seed.
//     Coordinates 1–3 give the position uniformly in the cube [−p_box, p_box]³ [m]; 4–6 give
//     the rotation uniformly (Haar) over SO(3) by Shoemake's map to a unit quaternion.
//     The default p_box = 1.5 m lets E reach 5.4, well above the analytic level 1.
//  2. Sublevel-boundary search. Each sample (p, r = log R, |r| ≤ π) spans the ray
//     g(s) = (s p, exp(s hat(r))), s ∈ (0, 1], along which E is strictly increasing. The ray
//     is scanned (ray_steps points uniform in s, and ray_steps/2 more, geometric in s, below
//     the first uniform one) and the first violating scan interval is bisected
//     (bisection_iters halvings) down to the smallest violating s found: the smallest
//     violating E along that ray, within the scan's resolution. Every evaluated point that
//     violates a condition is a candidate for that condition.
//  3. Refinement (estimator_refine.cpp): for each of the three smooth conditions, the
//     refine_per_condition lowest-E, mutually distinct candidates start an Ipopt solve.
//  4. c* = the smallest E over all verified violating points, with the binding condition
//     and its minimiser; min(c*, 1) is the effective level, since E(g_ee) < 1 ⇒ φ(R_ee) < 1
//     ⇒ |θ_ee| < π/2, the analytic domain of (11).
//
// What is proven: nothing, by this file. The value is an UPPER bound on the true c*: a
// violating point was found at that level (re-evaluated in double). Below it, no violation
// was found among the evaluated points, which is evidence, not a proof; a rigorous lower
// bound would need interval or sum-of-squares arguments. Inside {E < c*}, if the value is
// right, E(g_ee(t)) is non-increasing along the estimator (checked by simulate_estimator in
// the tests, and along loop (B), which has the same estimator dynamics).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <stdexcept>

#include "common/progress.hpp"
#include "roa/estimator.hpp"
#include "roa/estimator_eval.hpp"
#include "scenario/format.hpp"

namespace vff::roa {

using namespace est;

namespace {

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

/// Steps 1 and 2: every design point and its ray; \return the rays scanned.
long sample_design(Search& S, const EstimatorRoaOptions& opt, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::array<double, 6> shift;
  for (double& s : shift) s = unit(rng);
  long rays = 0;
  for (int k = 0; k < opt.samples; ++k) {
    if (progress && k > 0 && progress->due()) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      progress->update("sampling " + progress_text::count(k, opt.samples, el > 0 ? k / el : 0, "points"),
                       static_cast<double>(k) / opt.samples);
    }
    const Pose<double> g = design_pose(static_cast<std::uint64_t>(k), shift, opt.p_box);
    const EstimatorPoint p = S.eval(g);
    for (int q = 0; q < kEstimatorConditions; ++q)
      if (p.violated[q]) S.candidates[q].push_back({p.E, g, "sample"});
    if (opt.ray_steps > 0) {
      search_ray(S, g, opt);
      ++rays;
    }
  }
  return rays;
}

/// The lowest violating E found so far and its condition, for a progress line.
std::string lowest_violation(const EstimatorRoa& R) {
  const ConditionMinimum* low = nullptr;
  for (const ConditionMinimum& cm : R.per_condition)
    if (cm.found && (!low || cm.E < low->E)) low = &cm;
  if (!low) return "no violating point";
  std::string t = "lowest violating E ";  // appended: GCC 12 warns (-Wrestrict) on "literal" + std::string
  t += progress_text::number(low->E);
  t += " (" + low->condition + ")";
  return t;
}

}  // namespace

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

EstimatorRoa estimate_c_star(const Model& m, const EstimatorRoaOptions& opt, Progress* progress) {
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
    R.statement = "The estimator set is empty: the true target is not in front of the camera.";
    return finish();
  }

  const auto phase = [progress](const std::string& text) {
    if (progress) progress->note(text);
  };
  Search S(c, opt.e_min);
  phase("sampling: " + std::to_string(opt.samples) + " design points and their rays");
  R.rays = sample_design(S, opt, progress);
  R.samples = opt.samples;

  for (int q = 0; q < kEstimatorConditions; ++q) {
    ConditionMinimum& cm = R.per_condition[q];
    for (const Candidate& cand : S.candidates[q]) lower_minimum(cm, cand.E, cand.g, cand.source);
  }
  phase("sampling done: " + std::to_string(S.evaluations) + " evaluations, " + lowest_violation(R));
  // Refinement of the smooth conditions, from distinct low-E candidates of each.
  std::vector<std::pair<int, Candidate>> starts;
  for (int q = 0; q < kSmoothConditions; ++q)
    for (const Candidate& start : distinct_lowest(S.candidates[q], opt.refine_per_condition, kDistinctMinima))
      starts.emplace_back(q, start);
  if (!starts.empty()) phase("refinement: " + std::to_string(starts.size()) + " Ipopt solves from the lowest candidates");
  for (size_t i = 0; i < starts.size(); ++i) {
    const int q = starts[i].first;
    if (progress)
      progress->update("refinement: solve " + std::to_string(i + 1) + "/" + std::to_string(starts.size()) + " (" +
                           R.per_condition[q].condition + ")",
                       static_cast<double>(i) / static_cast<double>(starts.size()));
    R.solves.push_back(refine(c, q, starts[i].second, opt, S, R.per_condition[q]));
  }
  if (!starts.empty()) phase("refinement done: " + lowest_violation(R));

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
  R.adopt_binding(b);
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

void EstimatorRoa::adopt_binding(const ConditionMinimum& b) {
  outcome = EstimatorRoaOutcome::violation_found;
  c_star = b.E;
  binding = b.condition;
  g_min = b.g_ee;
  rotation_vector_min = b.rotation_vector;
  theta_min = b.theta;
  point_min = b.point;
  c_effective = std::min(c_star, c_analytic);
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

}  // namespace vff::roa
