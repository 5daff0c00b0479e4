// vff — command-line front end.
//   vff simulate SCENARIO [--model A|B] [--out DIR] [--t-end T] [--rtol R] [--atol A] [--method bdf|adams]
// Exit status: 0 finished run, 2 bad input (one line on stderr), 3 run ended in a failure event.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "certificate/certificate.hpp"
#include "closed_loop/simulate.hpp"
#include "certificate_report.hpp"
#include "output.hpp"
#include "scenario/scenario.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitCheckFailed = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitFailureEvent = 3;

struct SimulateArgs {
  std::string scenario;
  std::string model;
  std::string out = "vff-out";
  double t_end = 0, rtol = 0, atol = 0;
  std::string method;
  std::string excite;  ///< certify: excitation spec key=value,...
};

/// Apply command-line overrides to the completed scenario and validate the result again,
/// so that an override is checked exactly like a key in the file (e.g. --model A needs a
/// start on the constraint) and the echo stays a valid scenario.
vff::Model load_with_overrides(const SimulateArgs& a) {
  vff::Model m = vff::load_scenario(a.scenario);
  nlohmann::json e = m.echo;
  bool changed = false;
  if (!a.model.empty() && e["simulation"]["model"] != a.model) {
    e["simulation"]["model"] = a.model;
    e["initial"].erase(a.model == "A" ? "qd" : "s");  // the other loop's initial velocity key
    changed = true;
  }
  auto set = [&](const char* key, double v) {
    if (v > 0) {
      e["simulation"][key] = v;
      changed = true;
    }
  };
  set("t_end", a.t_end);
  set("rtol", a.rtol);
  set("atol", a.atol);
  if (!a.method.empty()) {
    e["simulation"]["method"] = a.method;
    changed = true;
  }
  return changed ? vff::load_scenario_string(e.dump(), a.scenario) : m;
}

int run_simulate(const SimulateArgs& a) {
  const vff::Model m = load_with_overrides(a);
  vff::Integrator integ;
  const vff::SimulationResult r = vff::simulate(m, integ);
  vff::reports::ensure_directory(a.out);
  vff::reports::write_trajectory_csv(a.out + "/trajectory.csv", m, r);
  const nlohmann::json s = vff::reports::summary_json(m, r);
  vff::reports::write_json(a.out + "/summary.json", s);
  const auto& mt = s["metrics"];
  std::printf("%s: loop %s, %s at t = %.6g s\n", m.name.c_str(), s["loop"].get<std::string>().c_str(),
              r.outcome().c_str(), r.run.t_final);
  for (const auto& e : r.run.events) std::printf("  event %-30s t = %.9g s\n", e.kind.c_str(), e.t);
  std::printf("  |e_c(T)| = %.3e  |e_e(T)| = %.3e  lambda(T) - lambda_d = %.3e  f_n(T) = %.6g N\n",
              mt["final_norm_e_c"].get<double>(), mt["final_norm_e_e"].get<double>(),
              mt["final_lambda_error"].get<double>(), mt["final_f_n_N"].get<double>());
  std::printf("  budget closure max rel %.2e; steps %ld, rhs %ld (+%ld for Jacobians), Jacobians %ld, wall %.3f s\n",
              mt["budget_closure_max_rel"].get<double>(), r.run.stats.steps, r.run.stats.rhs_evals,
              r.run.stats.rhs_evals_jac, r.run.stats.jac_evals, r.run.stats.wall_time);
  std::printf("  wrote %s/trajectory.csv, %s/summary.json\n", a.out.c_str(), a.out.c_str());
  return r.failed() ? kExitFailureEvent : kExitOk;
}

int run_certify(const SimulateArgs& a) {
  vff::Model m = load_with_overrides(a);
  if (!a.excite.empty()) {
    try {
      vff::apply_excitation_spec(m, a.excite);
    } catch (const std::invalid_argument& e) {
      throw vff::ScenarioError(e.what());
    }
  }
  vff::Integrator integ;
  const vff::CertificateResult c = vff::certify(m, integ);
  vff::reports::ensure_directory(a.out);
  vff::reports::write_trajectory_csv(a.out + "/trajectory.csv", m, c.run);
  vff::reports::write_json(a.out + "/certificate.json", c.certificate);
  vff::reports::write_certificate_report(a.out, c.certificate, c.series);
  std::fputs(c.brief().c_str(), stdout);
  std::printf("\nwrote %s/report.html, %s/certificate.json, %s/trajectory.csv (%.2f s)\n", a.out.c_str(), a.out.c_str(),
              a.out.c_str(), c.certificate["wall_time_s"].get<double>());
  if (c.failed_run) return kExitFailureEvent;
  return c.pass ? kExitOk : kExitCheckFailed;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vff: verify the passivity-based dynamic visual force feedback controller"};
  app.require_subcommand(1);
  app.set_version_flag("--version", VFF_VERSION);
  SimulateArgs sa;
  CLI::App* sim = app.add_subcommand("simulate", "integrate the closed loop and write trajectory.csv, summary.json");
  sim->add_option("scenario", sa.scenario, "scenario YAML file")->required()->check(CLI::ExistingFile);
  sim->add_option("--model", sa.model, "closed loop: A (the paper's (27)+(33)) or B (physical)")
      ->check(CLI::IsMember({"A", "B"}));
  sim->add_option("--out", sa.out, "output directory (created)")->capture_default_str();
  sim->add_option("--t-end", sa.t_end, "horizon [s]")->check(CLI::PositiveNumber);
  sim->add_option("--rtol", sa.rtol, "relative tolerance")->check(CLI::Range(1e-14, 1e-2));
  sim->add_option("--atol", sa.atol, "absolute tolerance")->check(CLI::PositiveNumber);
  sim->add_option("--method", sa.method, "bdf or adams")->check(CLI::IsMember({"bdf", "adams"}));
  SimulateArgs ca;
  ca.out = "vff-out";
  CLI::App* cert = app.add_subcommand("certify", "simulate and check the paper's claims (MODEL.md §8); writes certificate.json, report.html");
  cert->add_option("scenario", ca.scenario, "scenario YAML file")->required()->check(CLI::ExistingFile);
  cert->add_option("--model", ca.model, "closed loop: A or B")->check(CLI::IsMember({"A", "B"}));
  cert->add_option("--out", ca.out, "output directory (created)")->capture_default_str();
  cert->add_option("--t-end", ca.t_end, "horizon [s]")->check(CLI::PositiveNumber);
  cert->add_option("--rtol", ca.rtol, "relative tolerance")->check(CLI::Range(1e-14, 1e-2));
  cert->add_option("--atol", ca.atol, "absolute tolerance")->check(CLI::PositiveNumber);
  cert->add_option("--method", ca.method, "bdf or adams")->check(CLI::IsMember({"bdf", "adams"}));
  cert->add_option("--excite", ca.excite,
                   "excitation of the passivity check, key=value,... (seed, sines, f_min, f_max, amplitude_s, amplitude_F, amplitude_c, amplitude_e)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "vff: %s\n", e.what());
    return kExitBadInput;
  }
  try {
    if (*sim) return run_simulate(sa);
    if (*cert) return run_certify(ca);
  } catch (const vff::ScenarioError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vff: %s\n", e.what());
    return kExitBadInput;
  }
  return kExitOk;
}
