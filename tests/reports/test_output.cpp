// The writers of `vff simulate` (reports/output.hpp): trajectory.csv's columns and rows, and
// summary.json's fields, on a short run of the paper scenario.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"
#include "output.hpp"
#include "scenario/scenario.hpp"
#include "support/process.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace vff;
using namespace vff::test;

namespace {
constexpr double kTEnd = 0.35;  ///< [s]: past the impact at ≈ 0.289 s

struct Run {
  Model m;
  SimulationResult r;
};

const Run& short_run() {
  static const Run run = [] {
    Run x{load_scenario(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml"), {}};
    x.m.sim.t_end = kTEnd;
    Integrator integ;
    x.r = simulate(x.m, integ);
    return x;
  }();
  return run;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}
}  // namespace

TEST_CASE("output: trajectory.csv has the named columns and one row per output row, at full precision", "[output]") {
  const Run& run = short_run();
  const fs::path dir = fresh_dir("report_output_csv");
  reports::write_trajectory_csv((dir / "trajectory.csv").string(), run.m, run.r);
  std::stringstream csv(read_file(dir / "trajectory.csv"));
  std::string header;
  REQUIRE(std::getline(csv, header));
  const std::vector<std::string> cols = reports::trajectory_columns(run.m);
  CHECK(split(header) == cols);
  const int n = run.m.plant.robot.dof();
  // t, q, qd, mode, phi, lambda, f_n, F_e, s, 4 × 6 errors, 8 budget terms, tau, eR, drift, e_kin
  CHECK(cols.size() == static_cast<std::size_t>(1 + 3 * n + 5 + n + 24 + 8 + 2 + 6));
  CHECK(cols.front() == "t [s]");
  CHECK(cols[1] == "q1 [rad]");
  CHECK(cols.back() == "e_kin_wz [1]");

  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(csv, line);) rows.push_back(split(line));
  REQUIRE(rows.size() == run.r.diag.size());
  for (const auto& row : rows) REQUIRE(row.size() == cols.size());
  // values are the diagnostics, %.17g: they read back exactly
  const std::size_t mode_col = 1 + 2 * n, V_col = 1 + 2 * n + 5 + n + 24;
  CHECK(cols[mode_col].rfind("mode", 0) == 0);
  CHECK(cols[V_col] == "V [1]");
  for (std::size_t i : {std::size_t{0}, rows.size() / 2, rows.size() - 1}) {
    const Diagnostics& d = run.r.diag[i];
    CHECK(std::stod(rows[i][0]) == d.t);
    CHECK(std::stod(rows[i][1]) == d.q(0));
    CHECK(std::stoi(rows[i][mode_col]) == d.mode);
    CHECK(std::stod(rows[i][V_col]) == d.V);
  }
  // the impact appears twice: the rows before and after the jump share their time
  std::size_t repeated = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) repeated += rows[i][0] == rows[i - 1][0];
  CHECK(repeated == run.r.run.events.size());
}

TEST_CASE("output: summary.json holds the scenario, the errors, the events and the run's metrics", "[output]") {
  const Run& run = short_run();
  const RunMetrics mt = run_metrics(run.m, run.r);
  const json s = reports::summary_json(run.m, run.r, mt);
  CHECK(s["scenario"] == run.m.echo);
  CHECK(s["loop"] == "B");
  CHECK(s["outcome"] == "finished");
  CHECK(s["t_final"].get<double>() == run.r.run.t_final);
  CHECK(s["set_point"]["lambda_d"].get<double>() == run.m.ctrl.lambda_d);
  CHECK(s["initial"]["t"].get<double>() == run.r.initial.t);
  CHECK(s["final"]["norm_e_c"].get<double>() == run.r.final.e_c.norm());
  REQUIRE(s["events"].size() == 1);
  CHECK(s["events"][0]["kind"] == "impact");
  CHECK(s["integrator"]["output_rows"].get<std::size_t>() == run.r.run.traj.rows());
  CHECK(s["integrator"]["method"] == "bdf");

  const json& j = s["metrics"];
  CHECK(j["impacts"] == 1);
  CHECK(j["separations"] == 0);
  CHECK(j["first_impact_time_s"].get<double>() == run.r.run.events[0].t);
  CHECK(j["first_impulse_P_N_s"].is_number());
  CHECK(j["max_abs_phi_in_contact_m"].get<double>() == *mt.max_abs_phi_in_contact_m);
  CHECK(j["budget_closure_max_rel"].get<double>() == mt.budget_closure_max_rel);
  CHECK(j["final_norm_e_c"].get<double>() == mt.final_norm_e_c);
  // the closure ratio and its floor are the certificate's (MODEL.md §8, check 1)
  CHECK(j["budget_closure_floor"].get<double>() == ratio_floor(run.r.diag, run.m.cert.floor));
  double worst = 0;
  for (const auto& d : run.r.diag) worst = std::max(worst, closure_ratio(d, mt.budget_closure_floor));
  CHECK(mt.budget_closure_max_rel == worst);
  CHECK(mt.budget_closure_max_rel < run.m.cert.closure_tol);

  // before the impact: no contact maxima (null), no impact fields (absent)
  Model early = run.m;
  early.sim.t_end = 0.1;
  Integrator integ;
  const SimulationResult r0 = simulate(early, integ);
  const json m0 = reports::summary_json(early, r0, run_metrics(early, r0))["metrics"];
  CHECK(m0["max_abs_phi_in_contact_m"].is_null());
  CHECK_FALSE(m0.contains("first_impact_time_s"));
  CHECK(m0["impacts"] == 0);
}
