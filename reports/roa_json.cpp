// roa.json and estimator.json: the one place the ROA results become JSON.
#include "roa_json.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "json_number.hpp"

namespace vff::reports {

using json = nlohmann::json;

namespace {

nlohmann::json vec_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(finite_or_null(v(i)));
  return a;
}

nlohmann::json point_json(const roa::EstimatorPoint& p) {
  return {{"E", finite_or_null(p.E)},
          {"D", finite_or_null(p.D)},
          {"eR_norm", finite_or_null(p.eR_norm)},
          {"min_depth_estimated_m", finite_or_null(p.min_depth_est)},
          {"min_depth_true_m", finite_or_null(p.min_depth_true)},
          {"image_rank", p.image_rank},
          {"image_sigma_ratio", finite_or_null(p.image_sigma_ratio)},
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

json rings_json(const roa::Region2D& r) {
  json rings = json::array();
  for (const roa::Ring& ring : r.rings) {
    json pts = json::array();
    for (const roa::Point2& p : ring.vertices) pts.push_back({p[0], p[1]});
    rings.push_back({{"signed_area", ring.signed_area}, {"vertices", pts}});
  }
  return rings;
}

json region_json(const roa::RegionSummary& r) {
  json j = {{"dims", r.dims}, {"inside", r.inside}, {"total", r.total}, {"measure", r.measure()}, {"brief", r.brief()}};
  if (r.dims == 1) {
    j["interval"] = {{"found", r.interval.found},       {"lo", r.interval.lo},
                     {"hi", r.interval.hi},             {"lo_inside", r.interval.lo_inside},
                     {"hi_inside", r.interval.hi_inside}, {"lo_at_edge", r.interval.lo_at_edge},
                     {"hi_at_edge", r.interval.hi_at_edge}};
  } else if (r.dims == 2) {
    j["cells"] = {{"area", r.cells.area},
                  {"components", r.cells.components},
                  {"holes", r.cells.holes},
                  {"rings", rings_json(r.cells)}};
    j["alpha_shape"] = {{"area", r.alpha.area},
                        {"components", r.alpha.components},
                        {"holes", r.alpha.holes},
                        {"rings", rings_json(r.alpha)}};
  } else if (r.dims == 3) {
    j["cells_volume"] = r.cells3.volume;
    j["alpha_shape_volume"] = r.alpha3.volume;
    j["convex_hull_volume"] = r.hull.volume;
  }
  return j;
}


json soundness_json(const roa::Soundness& s, const std::vector<roa::Axis>& axes) {
  json v = json::array();
  for (const roa::Violation& x : s.violations) {
    json at = json::object();
    for (size_t k = 0; k < axes.size() && k < x.x.size(); ++k) at[axes[k].name] = x.x[k];
    v.push_back({{"index", x.index}, {"at", at}, {"what", x.what}});
  }
  return {{"c", s.c},
          {"inside", s.inside},
          {"reached_horizon", s.reached_horizon},
          {"arm_failures", s.arm_failures},
          {"inside_labels", s.inside_labels},
          {"violations", v},
          {"sound", s.sound()},
          {"verdict", s.verdict()}};
}

json throughput_json(const std::optional<roa::Throughput>& t) {
  if (!t) return nullptr;
  return {{"threads", t->threads},
          {"ranks", t->ranks},
          {"computed", t->computed},
          {"resumed", t->resumed},
          {"wall_time_s", t->wall_time_s},
          {"runner_time_s", t->runner_time_s},
          {"samples_per_s", t->samples_per_s},
          {"hardware_threads", t->hardware_threads}};
}

json map_json(const roa::SweepSummary& s) {
  json map = {{"index", json::array()}, {"label", json::array()}, {"E_ee0", json::array()}};
  for (size_t k = 0; k < s.axes.size(); ++k) map[s.axes[k].name] = json::array();
  for (const roa::Sample& x : s.samples) {
    map["index"].push_back(x.index);
    map["label"].push_back(x.result.label);
    map["E_ee0"].push_back(finite_or_null(x.result.E_ee0));
    for (size_t k = 0; k < s.axes.size(); ++k) map[s.axes[k].name].push_back(x.x[k]);
  }
  return map;
}

json conservativeness_json(const roa::Conservativeness& k) {
  return {{"ratio", finite_or_null(k.ratio)},
          {"certified_measure", k.certified_measure},
          {"estimator_converged_measure", k.estimator_converged_measure},
          {"certified_fine_measure", k.certified_fine_measure},
          {"certified_samples", k.certified_samples},
          {"certified_and_estimator_converged", k.certified_and_estimator_converged},
          {"meaning",
           "certified measure / measure of the starts from which the estimator alone converges without leaving "
           "|ê_R| ≤ 1 (both on the sweep's cells): both speak of the estimator only"}};
}

}  // namespace

json proof_json(const proof::ProofResult& p, double c_hi) {
  json box = json::array();
  for (size_t i = 0; i < 6; ++i) box.push_back({p.resisting_box.lo[i], p.resisting_box.hi[i]});
  return {{"c_lo", p.c_lo},
          {"c_lo_is", "proven_lower_bound"},
          {"claim", "proven: every g_ee with 0 < E(g_ee) < c_lo has D > 0, |e_hat_R| < 1, every estimated feature "
                    "deeper than z_min and a regular image Jacobian (interval arithmetic with outward rounding, MPFI)"},
          {"method", "quadratic form D = x^T S x with an interval Cholesky near g_ee = I, interval branch and bound "
                     "over (p, quaternion vector part), lowest E first, elsewhere; e_hat_e enclosed in a structured "
                     "centred form (J = J0 L + F, dJ/dx by interval AD) that never encloses J(X)^+"},
          {"c_hi", finite_or_null(c_hi)},
          {"gap_ratio", c_hi > 0 && std::isfinite(c_hi) ? json(p.c_lo / c_hi) : json(nullptr)},
          {"c_in", p.c_in},
          {"boxes", p.boxes},
          {"verified", p.verified},
          {"discarded", p.discarded},
          {"split", p.split},
          {"unverified", p.unverified},
          {"pending", p.pending},
          {"depth", p.depth},
          {"boxes_by_depth", p.boxes_by_depth},
          {"resisting", p.resisting},
          {"resisting_box", p.resisting.empty() ? json(nullptr) : box},
          {"wall_time_s", p.wall_time_s}};
}

std::string proof_line(const proof::ProofResult& p, double c_hi) {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "proven: c* >= c_lo = %.6g (interval proof: inner level %.3g, %ld boxes, depth %d%s%s, %.2f s); "
                "sampled: c* <= %.6g; ratio %.3g\n",
                p.c_lo, p.c_in, p.boxes, p.depth, p.resisting.empty() ? "" : ", stopped by ", p.resisting.c_str(),
                p.wall_time_s, c_hi, c_hi > 0 && std::isfinite(c_hi) ? p.c_lo / c_hi : 0.0);
  return buf;
}

json estimator_json(const roa::EstimatorRoa& r, const proof::ProofResult* proven) {
  nlohmann::json J;
  J["schema"] = "vff.roa_estimator/1";
  J["outcome"] = roa::outcome_name(r.outcome);
  J["message"] = r.message;
  J["c_star"] = finite_or_null(r.c_star);
  J["c_star_is"] = r.outcome == roa::EstimatorRoaOutcome::violation_found      ? "upper_bound"
                    : r.outcome == roa::EstimatorRoaOutcome::no_violation_found ? "not_bounded_by_the_search"
                                                                            : "exact_zero";
  J["binding"] = r.binding;
  if (r.outcome == roa::EstimatorRoaOutcome::violation_found) {
    J["minimiser"] = pose_json(r.g_min);
    J["minimiser"]["point"] = point_json(r.point_min);
  } else {
    J["minimiser"] = nullptr;
  }
  J["per_condition"] = nlohmann::json::array();
  for (const roa::ConditionMinimum& cm : r.per_condition) {
    nlohmann::json c = {{"condition", cm.condition},
                        {"found", cm.found},
                        {"E_min", finite_or_null(cm.E)},
                        {"violating_points", cm.violating_points}};
    if (cm.found) {
      c["source"] = cm.source;
      c["minimiser"] = pose_json(cm.g_ee);
      c["minimiser"]["point"] = point_json(cm.point);
    }
    J["per_condition"].push_back(c);
  }
  J["proven"] = proven ? proof_json(*proven, std::min(r.c_star, r.c_analytic)) : json(nullptr);
  J["c_analytic"] = r.c_analytic;
  J["c_analytic_reason"] = "(11): E(g_ee) < 1 => phi(R_ee) < 1 => |theta_ee| < pi/2";
  J["c_effective"] = finite_or_null(r.c_effective);
  J["min_depth_true_m"] = finite_or_null(r.min_depth_true);
  J["samples"] = r.samples;
  J["rays"] = r.rays;
  J["evaluations"] = r.evaluations;
  J["evaluations_below_c_star"] = r.evaluations_below;
  nlohmann::json solves = nlohmann::json::array();
  std::map<std::string, int> st;
  for (const roa::IpoptSolveRecord& s : r.solves) {
    ++st[s.status_name];
    solves.push_back({{"condition", s.condition},
                      {"status", s.status},
                      {"status_name", s.status_name},
                      {"iterations", s.iterations},
                      {"E_start", finite_or_null(s.E_start)},
                      {"E_end", finite_or_null(s.E_end)},
                      {"h_end", finite_or_null(s.h_end)},
                      {"g_end", pose_json(s.g_end)},
                      {"verified", s.verified},
                      {"improved", s.improved},
                      {"wall_time_s", s.wall_time_s}});
  }
  J["ipopt"] = {{"solves", r.solves.size()}, {"statuses", st}, {"runs", solves}};
  const roa::EstimatorRoaOptions& o = r.options;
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

json sweep_json(const roa::SweepSummary& s) {
  json axes = json::array();
  for (const roa::Axis& a : s.axes)
    axes.push_back({{"name", a.name}, {"min", a.min}, {"max", a.max}, {"count", a.count}, {"spec", a.spec()}});
  const roa::SweepRegions& R = s.regions;
  return {
      {"schema", "vff.roa/1"},
      {"scenario", s.scenario},
      {"source", s.source},
      {"variant", s.variant},
      {"loop", "B"},
      {"axes", axes},
      {"horizon_s", s.horizon_s},
      {"convergence_tol", s.convergence_tol},
      {"output_dt_s", s.output_dt_s},
      {"project_in_free_flight", s.project_in_free_flight},
      {"samples", static_cast<std::int64_t>(s.samples.size())},
      {"labels", s.labels},
      {"c_star", finite_or_null(s.level.c)},
      {"c_source", s.level.source},
      {"c_analytic", s.c_analytic},
      {"estimator", s.level.estimate ? estimator_json(*s.level.estimate, s.level.proven ? &*s.level.proven : nullptr)
                                     : json(nullptr)},
      {"regions",
       {{"converged", region_json(R.converged)},
        {"converged_any", region_json(R.converged_any)},
        {"estimator_converged", region_json(R.estimator_converged)},
        {"certified_samples", region_json(R.certified_samples)},
        {"certified", region_json(R.certified)},
        {"proven", R.proven ? region_json(*R.proven) : json(nullptr)}}},
      {"conservativeness", conservativeness_json(s.conservativeness)},
      {"certified_vs_arm",
       {{"labels", s.certified_labels},
        {"meaning",
         "outcome of loop (B) for the starts inside the certified estimator set: a failure here is the arm's "
         "(label reason), not the certificate's"}}},
      {"soundness", soundness_json(s.soundness, s.axes)},
      {"map", map_json(s)},
      {"throughput", throughput_json(s.throughput)},
  };
}

json comparison_json(const std::vector<roa::SweepComparison>& c) {
  json out = json::array();
  for (const roa::SweepComparison& r : c)
    out.push_back({{"variant", r.variant},
                   {"both", r.both},
                   {"main_only", r.main_only},
                   {"variant_only", r.variant_only},
                   {"main_area", r.main_area},
                   {"variant_area", r.variant_area}});
  return out;
}

json roa_json(const roa::SweepSummary& main, const std::vector<roa::SweepSummary>& variants,
              const std::vector<roa::SweepComparison>& comparison) {
  json doc = sweep_json(main);
  std::vector<json> v;
  for (const roa::SweepSummary& s : variants) v.push_back(sweep_json(s));
  doc["variants"] = v;
  doc["comparison"] = comparison_json(comparison);
  return doc;
}

}  // namespace vff::reports
