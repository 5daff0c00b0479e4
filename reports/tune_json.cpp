#include "tune_json.hpp"

#include <limits>

#include "roa_json.hpp"

#include <cmath>

#include "json_number.hpp"

namespace vff::reports {

namespace {

nlohmann::json eval_json(const TuneEval& e) {
  return {{"ok", e.ok},
          {"failure", e.failure},
          {"objective", e.objective},
          {"constraints", e.constraints},
          {"gradient", e.grad},
          {"peak_tau_Nm", e.peak_tau},
          {"peak_tau_ratio", e.peak_tau_ratio},
          {"peak_f_n_overshoot", e.peak_overshoot},
          {"level", e.level},
          {"level_binding", e.level_binding},
          {"level_branches", e.level_branches},
          {"wall_time_s", e.wall_time}};
}
}  // namespace

nlohmann::json tune_json(const TuneResult& r) {
  auto estimate = [](const std::shared_ptr<const roa::EstimatorRoa>& e) -> nlohmann::json {
    if (!e) return nullptr;
    return {{"c_star", finite_or_null(e->c_star)}, {"c_effective", e->c_effective}, {"binding", e->binding},
            {"theta_min_rad", e->theta_min}, {"message", e->message}};
  };
  nlohmann::json level = nullptr;
  if (r.c_req > 0)
    level = {{"c_req", r.c_req},
             {"method",
              "one constraint 1 - min(c_b, c_fixed)/c_req <= 0 per branch b of D<=0 (a distinct minimum at the "
              "start, followed to K_e by one Ipopt solve; gradient by the envelope theorem); global estimates "
              "(estimate_c_star) at the start and at the tuned gains"},
             {"global_before", estimate(r.level_before)},
             {"global_after", estimate(r.level_after)},
             {"tracked_before", r.before.level},
             {"tracked_after", r.after.level},
             {"branches_before", r.before.level_branches},
             {"branches_after", r.after.level_branches},
             {"c_star_before", r.c_star_before},
             {"c_star_after", r.c_star_after},
             {"c_star_after_source", r.c_star_after_source},
             {"met", r.level_met},
             // tuning.c_req_proven: the proven lower levels (null when not asked)
             {"proven_before", r.proven_before ? proof_json(*r.proven_before, r.c_star_before) : nlohmann::json(nullptr)},
             {"proven_after", r.proven_after ? proof_json(*r.proven_after, r.c_star_after) : nlohmann::json(nullptr)},
             {"proven_met", r.proven_after ? nlohmann::json(r.proven_met) : nlohmann::json(nullptr)}};
  nlohmann::json hist = nlohmann::json::array();
  for (const auto& it : r.history)
    hist.push_back({{"iter", it.iter}, {"restoration", it.restoration}, {"objective", it.objective},
                    {"constraint_violation", it.inf_pr}, {"gains", it.gains}});
  // KKT measures and multipliers at Ipopt's last iterate: null where Ipopt had none.
  const IpoptFinal& f = r.ipopt_final;
  nlohmann::json last = nullptr;
  if (f.known)
    last = {{"note", "at Ipopt's last iterate, which is not gains_after when best_evaluation > 0"},
            {"nlp_error", f.nlp_error},
            {"dual_infeasibility", f.dual_infeasibility},
            {"constraint_violation", f.constraint_violation},
            {"complementarity", f.complementarity},
            {"norm", "max, unscaled"},
            {"constraint_multipliers", f.lambda},
            {"bound_multipliers_lower", f.z_lower},
            {"bound_multipliers_upper", f.z_upper},
            {"bound_multipliers_variables", f.log_variables ? "ln k" : "k"},
            {"lagrangian_gradient", f.lagrangian_gradient.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.lagrangian_gradient)},
            {"constraints", f.constraints.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.constraints)}};
  const nlohmann::json ipopt = {{"status", r.status},     {"name", r.status_name}, {"meaning", r.status_meaning},
                                {"success", r.success()}, {"last_iterate", last}};
  return {{"schema", "vff.tune/1"},
          {"ipopt", ipopt},
          {"free_gains", r.free_names},
          {"gains_before", r.k0},
          {"gains_after", r.k},
          {"before", eval_json(r.before)},
          {"after", eval_json(r.after)},
          {"iterations", r.iterations},
          {"history", hist},
          {"evaluations", r.evaluations},
          {"gradient_evaluations", r.gradient_evaluations},
          {"failed_evaluations", r.failed_evaluations},
          {"best_evaluation", r.best_evaluation},
          {"level", level},
          {"gradient_check",
           {{"method", "central differences, relative step per gain, both at the check tolerances"},
            {"max_relative_error", finite_or_null(r.grad_check_error)},
            {"not_done", r.grad_check_not_done},
            {"at_tuning_tolerances",
             {{"sensitivity_gradient_time_s", r.sens_gradient_time},
              {"central_difference_time_s", r.fd_gradient_time},
              {"cost_ratio_fd_over_sens", r.sens_gradient_time > 0 ? r.fd_gradient_time / r.sens_gradient_time : 0.0},
              {"sensitivity_gradient_error", finite_or_null(r.sens_gradient_error)},
              {"central_difference_error", finite_or_null(r.fd_gradient_error)}}}}},
          {"wall_time_s", r.wall_time}};
}

nlohmann::json certificate_comparison_json(const CertificateComparison& c) {
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& row : c.rows)
    checks.push_back({{"id", name(row.id)}, {"title", title(row.id)}, {"before", name(row.before)},
                      {"after", name(row.after)}});
  return {{"before_pass", c.before_pass},
          {"after_pass", c.after_pass},
          {"passes_what_the_original_passes", c.kept},
          {"checks", checks}};
}

nlohmann::json tune_series_json(const TuneSeries& s) {
  return {{"t", s.t}, {"e_c", s.e_c}, {"e_e", s.e_e}, {"f_n", s.f_n}, {"tau", s.tau}};
}

DataFile tune_history_data(const TuneResult& r, const nlohmann::json& scenario) {
  DataFile f;
  Table& t = f.data;
  auto& iter = t.add_scalar("iter", "1", "Ipopt iteration", "iter");
  auto& rest = t.add_scalar("restoration", "1", "1 in Ipopt's restoration phase (objective and inf_pr are its problem's)",
                            "restoration");
  auto& obj = t.add_scalar("objective", "1", "tuning objective (MODEL.md section 10)", "objective");
  auto& inf = t.add_scalar("inf_pr", "1", "primal infeasibility", "inf_pr");
  iter.integer = rest.integer = true;
  ColumnGroup* gains = nullptr;
  if (!r.free_names.empty()) {
    std::vector<std::string> headers;
    for (const std::string& n : r.free_names) headers.push_back("gain_" + n);
    gains = &t.add("gains", "scenario units", "the free gains at the iterate", r.free_names, headers);
  }
  for (const TuneIteration& it : r.history) {
    iter.values.push_back(it.iter);
    rest.values.push_back(it.restoration ? 1 : 0);
    obj.values.push_back(it.objective);
    inf.values.push_back(it.inf_pr);
    if (gains)
      for (std::size_t k = 0; k < gains->width(); ++k)
        gains->values.push_back(k < it.gains.size() ? it.gains[k] : std::numeric_limits<double>::quiet_NaN());
  }
  t.rows = r.history.size();
  f.attributes = {{"scenario", scenario.dump(-1, ' ', true)}, {"status", r.status_name}, {"vff_version", VFF_VERSION}};
  return f;
}

}  // namespace vff::reports
