// Readers of the run's sections: simulation, excitation, initial (sections.hpp).
#include "scenario/sections.hpp"

namespace vff::scenario {

Read<SimOptions> read_simulation(const Reader& r, const Section& top) {
  const Section ss =
      r.child(top, "simulation", {"model", "t_end", "rtol", "atol", "output_dt", "method", "max_steps"});
  Read<SimOptions> out;
  SimOptions& sim = out.value;
  const SimOptions def;
  const std::string loop = r.choice(ss, "model", def.loop == LoopKind::A ? "A" : "B", {"A", "B"});
  sim.loop = loop == "A" ? LoopKind::A : LoopKind::B;
  sim.t_end = r.scalar(ss, "t_end", def.t_end, Rule::positive);
  sim.rtol = r.scalar(ss, "rtol", def.rtol, Rule::rtol);
  sim.atol = r.scalar(ss, "atol", def.atol, Rule::positive);
  sim.output_dt = r.scalar(ss, "output_dt", def.output_dt, Rule::positive);
  if (!(sim.output_dt <= sim.t_end))
    r.fail(ss.at("output_dt"), "must be <= simulation.t_end (" + shortest(sim.t_end) + "), got " +
                                   show(*ss.get("output_dt")));
  const std::string method = r.choice(ss, "method", def.method == Method::bdf ? "bdf" : "adams", {"bdf", "adams"});
  sim.method = method == "bdf" ? Method::bdf : Method::adams;
  sim.max_steps = r.integer(ss, "max_steps", def.max_steps, 1, kMaxExactInteger);
  out.echo = {{"model", loop},         {"t_end", sim.t_end},         {"rtol", sim.rtol},
              {"atol", sim.atol},      {"output_dt", sim.output_dt}, {"method", method},
              {"max_steps", sim.max_steps}};
  return out;
}

Read<Excitation> read_excitation(const Reader& r, const Section& top, int n) {
  const Section xs = r.child(top, "excitation", {"enabled", "seed", "sines", "f_min", "f_max", "amplitude_s",
                                                 "amplitude_F", "amplitude_c", "amplitude_e"});
  Read<Excitation> out;
  Excitation& ex = out.value;
  const Excitation def;
  ex.enabled = r.boolean(xs, "enabled", def.enabled);
  ex.seed = static_cast<unsigned long long>(r.integer(xs, "seed", static_cast<long>(def.seed), 0, kMaxExactInteger));
  ex.sines = static_cast<int>(r.integer(xs, "sines", def.sines, 1, kMaxSines));
  ex.f_min = r.scalar(xs, "f_min", def.f_min, Rule::positive);
  ex.f_max = r.scalar(xs, "f_max", def.f_max, Rule::positive);
  if (!(ex.f_max >= ex.f_min))
    r.fail(xs.at("f_max"), "must be >= excitation.f_min (" + shortest(ex.f_min) + "), got " + shortest(ex.f_max));
  ex.amp_s = r.scalar(xs, "amplitude_s", def.amp_s, Rule::nonneg);
  ex.amp_F = r.scalar(xs, "amplitude_F", def.amp_F, Rule::nonneg);
  ex.amp_c = r.scalar(xs, "amplitude_c", def.amp_c, Rule::nonneg);
  ex.amp_e = r.scalar(xs, "amplitude_e", def.amp_e, Rule::nonneg);
  ex.build(n);
  out.echo = {{"enabled", ex.enabled},   {"seed", ex.seed},         {"sines", ex.sines},
              {"f_min", ex.f_min},       {"f_max", ex.f_max},       {"amplitude_s", ex.amp_s},
              {"amplitude_F", ex.amp_F}, {"amplitude_c", ex.amp_c}, {"amplitude_e", ex.amp_e}};
  return out;
}

Read<InitialState> read_initial(const Reader& r, const Section& top, int n, bool model_a) {
  const Section is = r.child(top, "initial", {"q", model_a ? "s" : "qd", "F_e", "p_ee", "xi_theta_ee", "quat_ee"},
                             {model_a ? "qd" : "s"},
                             model_a ? "only used by simulation.model B" : "only used by simulation.model A");
  Read<InitialState> out;
  InitialState& init = out.value;
  const InitialState def;
  const std::string per_joint = "one per joint";
  const int paper_n = static_cast<int>(paper::kQ0.size());
  if (const auto nq = is.get("q")) {
    init.q = r.joint_vector(*nq, is.at("q"), n, per_joint);
  } else if (n == paper_n) {
    init.q = Eigen::Map<const VecNd>(paper::kQ0.data(), paper_n);
  } else {
    r.fail(is.at("q"), "must be given when the robot does not have " + std::to_string(paper_n) + " joints, got nothing");
  }
  init.qd = VecNd::Zero(n);
  init.s = VecNd::Zero(n);
  if (const auto v = is.get("qd")) init.qd = r.joint_vector(*v, is.at("qd"), n, per_joint);
  if (const auto v = is.get("s")) init.s = r.joint_vector(*v, is.at("s"), n, per_joint);
  init.F_e = r.scalar(is, "F_e", def.F_e, Rule::any);
  const Vec3d p_ee = r.vec3(is, "p_ee", paper::kP_ee);
  const Rotation rot_ee = r.rotation(is, "xi_theta_ee", "quat_ee", paper::kXi_ee);
  init.g_ee = Reader::pose_from(p_ee, rot_ee);
  json& ji = out.echo;
  ji["q"] = jvec(init.q);
  if (model_a)
    ji["s"] = jvec(init.s);
  else
    ji["qd"] = jvec(init.qd);
  ji["F_e"] = init.F_e;
  ji["p_ee"] = jvec(p_ee);
  rot_ee.echo(ji, "xi_theta_ee", "quat_ee");
  return out;
}

}  // namespace vff::scenario
