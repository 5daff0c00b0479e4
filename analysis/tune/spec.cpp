// Reader of the tuning section (MODEL.md §10; spec.hpp), with the loader's Reader.
#include "tune/spec.hpp"

#include <algorithm>
#include <cmath>

#include "control/gain_layout.hpp"
#include "scenario/sections.hpp"

namespace vff {

using namespace scenario;

namespace {

/// tuning.free: 1 to 5 distinct gain group names.
std::vector<std::string> read_free(const Reader& r, const Section& us, std::vector<std::string> def) {
  const auto nf = us.get("free");
  if (!nf) return def;
  if (!nf->IsSequence() || nf->size() < 1 || nf->size() > kGainGroups.size())
    r.fail(us.at("free"), "must be a list of 1 to 5 gain names (K_s, k_F, alpha, K_c, K_e), got " + show(*nf));
  std::vector<std::string> free;
  for (std::size_t i = 0; i < nf->size(); ++i) {
    const YAML::Node g = (*nf)[i];
    if (!g.IsScalar() || !gain_group_from_name(g.Scalar()))
      r.fail(idx(us.at("free"), i), "must be one of K_s, k_F, alpha, K_c, K_e, got " + show(g));
    if (std::find(free.begin(), free.end(), g.Scalar()) != free.end())
      r.fail(idx(us.at("free"), i), "duplicate gain name, got " + g.Scalar());
    free.push_back(g.Scalar());
  }
  return free;
}

/// tuning.initial_conditions: further g_ee(0), the initial section's defaults for missing keys.
json read_initial_conditions(const Reader& r, const Section& us, std::vector<Pose<double>>& g_ee) {
  json jics = json::array();
  const auto nl = us.get("initial_conditions");
  if (!nl) return jics;
  if (!nl->IsSequence())
    r.fail(us.at("initial_conditions"), "must be a list of {p_ee, xi_theta_ee | quat_ee}, got " + show(*nl));
  for (std::size_t i = 0; i < nl->size(); ++i) {
    const Section ic = r.section((*nl)[i], idx(us.at("initial_conditions"), i), {"p_ee", "xi_theta_ee", "quat_ee"});
    const Vec3d p = r.vec3(ic, "p_ee", paper::kP_ee);
    const Rotation rot = r.rotation(ic, "xi_theta_ee", "quat_ee", paper::kXi_ee);
    g_ee.push_back(Reader::pose_from(p, rot));
    json j;
    j["p_ee"] = jvec(p);
    rot.echo(j, "xi_theta_ee", "quat_ee");
    jics.push_back(j);
  }
  return jics;
}

}  // namespace

nlohmann::json read_tuning_spec(const Reader& r, const Section& top, const Model& m, TuningSpec& tun) {
  const TuningSpec def;
  tun = def;
  tun.present = top.has("tuning");
  if (!tun.present) return nullptr;
  const Section us = r.child(top, "tuning", {"free", "lower", "upper", "t_end", "w_c", "w_e", "w_lambda", "w_tau",
                                             "tau_max", "overshoot", "terminal_error", "c_req", "c_req_proven", "aggregate_p",
                                             "aggregate_window", "initial_conditions", "max_iterations", "tol", "rtol",
                                             "atol", "threads"});
  tun.free = read_free(r, us, def.free);
  tun.lower = r.scalar(us, "lower", def.lower, Rule::positive);
  tun.upper = r.scalar_up_to(us, "upper", def.upper, kMaxGain);  // the tuned gains must load again
  if (!(tun.upper > tun.lower))
    r.fail(us.at("upper"), "must be > tuning.lower (" + shortest(tun.lower) + "), got " + shortest(tun.upper));
  tun.t_end = r.scalar(us, "t_end", def.t_end, Rule::positive);
  const std::string excess = output_size_excess("each tuning run", "tuning.t_end", tun.t_end, "simulation.output_dt",
                                                m.sim.output_dt, m.plant.contact.max_events);
  if (!excess.empty()) r.fail(us.at("t_end"), excess);
  if (const auto nw = us.get("w_c")) {
    const auto v = r.numbers(*nw, us.at("w_c"), 6, 6, "a list of 6 numbers", Rule::nonneg);
    for (int i = 0; i < 6; ++i) tun.w_c(i) = v[i];
  }
  tun.w_e = r.scalar(us, "w_e", def.w_e, Rule::nonneg);
  tun.w_lambda = r.scalar(us, "w_lambda", def.w_lambda, Rule::nonneg);
  tun.w_tau = r.scalar(us, "w_tau", def.w_tau, Rule::nonneg);
  // tau_max: a number bounds every joint; `effort` bounds each by its own effort limit.
  const auto tau_node = us.get("tau_max");
  const bool tau_effort = tau_node && tau_node->IsScalar() && tau_node->Scalar() == "effort";
  if (tau_effort) {
    const std::vector<JointLimits>& lim = m.plant.robot.limits;
    const bool all = !lim.empty() && std::all_of(lim.begin(), lim.end(), [](const JointLimits& l) {
      return std::isfinite(l.effort);
    });
    if (!all)
      r.fail(us.at("tau_max"), "effort needs an effort limit on every joint (a URDF joint's <limit effort>), and this "
                               "arm has " + std::string(lim.empty() ? "none" : "joints without one"));
    for (const JointLimits& l : lim) tun.tau_effort.push_back(l.effort);
    tun.tau_max = 0;
  } else {
    tun.tau_max = r.scalar(us, "tau_max", def.tau_max, Rule::nonneg);
  }
  tun.overshoot = r.scalar(us, "overshoot", def.overshoot, Rule::any);
  tun.terminal_error = r.scalar(us, "terminal_error", def.terminal_error, Rule::any);
  if (tun.terminal_error == 0)
    r.fail(us.at("terminal_error"), "must be > 0 (a bound) or negative (no constraint), got 0");
  tun.c_req = r.scalar(us, "c_req", def.c_req, Rule::any);
  if (tun.c_req == 0 || tun.c_req > 1)
    r.fail(us.at("c_req"), "must be in (0, 1] (a level of E; 1 is the analytic bound of (11)) or negative (no "
                           "constraint), got " + shortest(tun.c_req));
  tun.c_req_proven = r.boolean(us, "c_req_proven", def.c_req_proven);
  if (tun.c_req_proven && tun.c_req < 0) r.fail(us.at("c_req_proven"), "needs tuning.c_req (a level to prove), which is negative");
  tun.aggregate_p = static_cast<int>(r.integer(us, "aggregate_p", def.aggregate_p, 1, kMaxAggregateP));
  tun.aggregate_window = r.scalar(us, "aggregate_window", def.aggregate_window, Rule::positive);
  const json jics = read_initial_conditions(r, us, tun.extra_g_ee);
  tun.max_iterations = static_cast<int>(r.integer(us, "max_iterations", def.max_iterations, 0, kMaxInt));
  tun.tol = r.scalar(us, "tol", def.tol, Rule::positive);
  tun.rtol = r.scalar(us, "rtol", def.rtol, Rule::rtol);
  tun.atol = r.scalar(us, "atol", def.atol, Rule::positive);
  tun.threads = static_cast<int>(r.integer(us, "threads", def.threads, 0, kMaxThreads));
  return {{"free", tun.free},
              {"lower", tun.lower},
              {"upper", tun.upper},
              {"t_end", tun.t_end},
              {"w_c", jvec(tun.w_c)},
              {"w_e", tun.w_e},
              {"w_lambda", tun.w_lambda},
              {"w_tau", tun.w_tau},
              {"tau_max", tau_effort ? json("effort") : json(tun.tau_max)},
              {"overshoot", tun.overshoot},
              {"terminal_error", tun.terminal_error},
              {"c_req", tun.c_req},
              {"c_req_proven", tun.c_req_proven},
              {"aggregate_p", tun.aggregate_p},
              {"aggregate_window", tun.aggregate_window},
              {"initial_conditions", jics},
              {"max_iterations", tun.max_iterations},
              {"tol", tun.tol},
              {"rtol", tun.rtol},
              {"atol", tun.atol},
              {"threads", tun.threads}};
}

}  // namespace vff
