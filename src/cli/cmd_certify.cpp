// vff certify SCENARIO [--out DIR] [--excite key=value,...] [simulation overrides]
#include <cstdio>
#include <memory>

#include "certificate/certificate.hpp"
#include "certificate_json.hpp"
#include "commands.hpp"
#include "scenario/scenario.hpp"

namespace vff::cli {

namespace {
struct CertifyArgs {
  ScenarioArgs sc;
  std::string out = "vff-out";
  std::string excite;  ///< excitation spec key=value,...
  OutputArgs output;
};

int run_certify(const CertifyArgs& a) {
  Study st = load_with_overrides(a.sc);
  Model& m = st.model;
  if (!a.excite.empty()) {
    try {
      apply_excitation_spec(m, a.excite);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(e.what());
    }
  }
  prepare_out(a.out);
  Integrator integ;
  const CertificateResult c = certify(m, st.cert, integ);
  const std::vector<std::string> wrote = reports::write_certificate(a.out, m, c, a.output.trajectory());
  std::fputs(c.brief().c_str(), stdout);
  std::printf("\nwrote %s (%.2f s)\n", list_files(wrote).c_str(), c.wall_time_s);
  if (c.failed_run) return kExitFailureEvent;
  return c.pass ? kExitOk : kExitCheckFailed;
}
}  // namespace

void register_certify(CLI::App& app, Registry& r) {
  auto a = std::make_shared<CertifyArgs>();
  CLI::App* sub = app.add_subcommand(
      "certify", "simulate and check the paper's claims (MODEL.md §8); writes certificate.json, report.html");
  add_scenario_options(*sub, a->sc);
  sub->add_option("--out", a->out, "output directory (created)")->capture_default_str();
  sub->add_option("--excite", a->excite,
                  "excitation of the passivity check, key=value,... (seed, sines, f_min, f_max, amplitude_s, "
                  "amplitude_F, amplitude_c, amplitude_e)");
  add_output_options(*sub, a->output, "the trajectory", true);
  r.push_back({sub, [a] { return run_certify(*a); }});
}

}  // namespace vff::cli
