// vff tune SCENARIO [--out DIR] [--max-iter N] [--no-gradient-check] [--progress auto|on|off]
//          [simulation overrides]
//
// Tunes the gains of the scenario's `tuning:` section (MODEL.md §10) with Ipopt and exact
// sensitivity gradients; writes tuned.yaml (the scenario with the tuned gains, a valid input
// to simulate, certify and roa), tune.json and tune.html (before/after, certificates of both).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "common/progress.hpp"
#include "output.hpp"
#include "scenario/scenario.hpp"
#include "tune/tune.hpp"
#include "tune_json.hpp"
#include "tune_report.hpp"

namespace vff::cli {

namespace {
struct TuneArgs {
  ScenarioArgs sc;
  std::string out = "vff-out";
  int max_iter = -1;
  bool no_check = false;
  bool no_certify = false;
  int print_level = 0;
  OutputArgs output;
  std::string progress = "auto";
};

int run_tune(const TuneArgs& a) {
  const Study st = load_with_overrides(a.sc);
  const Model& m = st.model;
  require_paper_world(m, "vff tune");
  if (!st.tuning.present) throw ScenarioError(m.source + ": tuning: the scenario has no tuning section (models/README.md)");
  if (m.sim.loop != LoopKind::B) throw ScenarioError(m.source + ": simulation.model: tuning needs B, got A");
  TuneOptions opt;
  opt.max_iterations = a.max_iter >= 0 ? a.max_iter : st.tuning.max_iterations;
  opt.tol = st.tuning.tol;
  opt.gradient_check = !a.no_check;
  opt.print_level = a.print_level;
  opt.proof.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));  // the result is the same for any count
  if (const std::string msg = opt.validate(); !msg.empty()) throw ScenarioError("vff tune: " + msg);
  prepare_out(a.out);
  Progress progress(progress_mode(a.progress), "vff tune: ");
  const TuneResult r = tune(m, st.tuning, opt, &progress);

  reports::ensure_directory(a.out);
  reports::write_file(a.out + "/tuned.yaml", "# " + m.name + " with the gains tuned by `vff tune` (MODEL.md §10); Ipopt: " +
                                                 r.status_name + "\n" + scenario_yaml(echo_relative_to(r.tuned.echo, a.out)));
  // The tuned file must load: check it now rather than hand the user a broken scenario.
  const Study reloaded = load_study(a.out + "/tuned.yaml");

  progress.note(a.no_certify ? "the runs of both over the tuning horizon"
                              : "certifying the original and the tuned scenario, and their runs over the tuning horizon");
  const TunedVerification v = verify_tuned(st, reloaded, !a.no_certify);
  progress.finish();
  nlohmann::json doc = reports::tune_json(r);
  doc["scenario"] = m.echo;
  doc["certificates"] = v.certificates ? reports::certificate_comparison_json(*v.certificates) : nlohmann::json::object();
  reports::write_json(a.out + "/tune.json", doc);
  reports::write_tune_report(a.out, doc, reports::tune_series_json(v.before), reports::tune_series_json(v.after));
  std::vector<std::string> wrote{a.out + "/tuned.yaml", a.out + "/tune.json", a.out + "/tune.html"};
  for (std::string& f : reports::write_data_files(a.out + "/tune_history", reports::tune_history_data(r, m.echo),
                                                  a.output.parsed()))
    wrote.push_back(std::move(f));
  std::fputs(r.brief().c_str(), stdout);
  if (!a.no_certify) {
    std::string lost;  // the checks the original passes and the tuned gains do not
    for (const CertificateComparison::Row& row : v.certificates->rows)
      if (row.before == Verdict::pass && row.after != Verdict::pass) lost += std::string(lost.empty() ? "" : ", ") + name(row.id);
    std::printf("certificate: before %s, after %s%s%s\n", v.certificates->before_pass ? "pass" : "fail",
                v.certificates->after_pass ? "pass" : "fail", lost.empty() ? "" : "; the tuned gains fail what the original passes: ",
                lost.c_str());
  }
  std::printf("\nwrote %s\n", list_files(wrote).c_str());
  // tuning.c_req_proven asks for a proven level: not proving it fails the run.
  return r.success() && r.proven_met ? kExitOk : kExitCheckFailed;
}
}  // namespace

void register_tune(CLI::App& app, Registry& r) {
  auto a = std::make_shared<TuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "tune", "optimise the gains with Ipopt and exact sensitivities (MODEL.md §10); writes tuned.yaml, tune.json, "
              "tune.html");
  add_scenario_options(*sub, a->sc);
  sub->add_option("--out", a->out, "output directory (created)")->capture_default_str();
  add_number(*sub, "--max-iter", a->max_iter, "Ipopt iterations (default: tuning.max_iterations)", 0, 2147483647);
  sub->add_flag("--no-gradient-check", a->no_check, "skip the central-difference check of the gradient at the start");
  sub->add_flag("--no-certify", a->no_certify, "skip certifying the original and the tuned scenario");
  add_output_options(*sub, a->output, "Ipopt's iterations (tune_history)", false);
  add_number(*sub, "--print-level", a->print_level, "Ipopt's print_level (0: silent)", 0, 12)->default_str("0");
  add_progress_option(*sub, a->progress, "Ipopt's iterations and the best objective so far");
  r.push_back({sub, [a] { return run_tune(*a); }});
}

}  // namespace vff::cli
