// The writers of `vff simulate` (reports/output.hpp): trajectory.csv's columns and rows, and
// summary.json's fields, on a short run of the paper scenario.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "common/study.hpp"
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
  CertificateOptions cert;
  SimulationResult r;
};

const Run& short_run() {
  static const Run run = [] {
    const Study st = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml");
    Run x{st.model, st.cert, {}};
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
  // t, q, qd, mode, phi, lambda, f_n, F_e, s, 4 × 6 errors, 10 budget terms (V, νᵀKν, the
  // seven r, V̇), tau, eR, drift, e_kin, event_side (no tau_applied: the paper's arm has no
  // effort limits)
  CHECK(cols.size() == static_cast<std::size_t>(1 + 3 * n + 5 + n + 24 + 10 + 2 + 6 + 1));
  CHECK(cols.front() == "t [s]");
  CHECK(cols[1] == "q1 [rad]");
  CHECK(cols[cols.size() - 2] == "e_kin_wz [1]");
  CHECK(cols.back().rfind("event_side [", 0) == 0);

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
  // every number is written as printf's %.17g writes it (the CSV is built with std::to_chars)
  for (std::size_t i : {std::size_t{0}, rows.size() / 2, rows.size() - 1})
    for (std::size_t k = 0; k < rows[i].size(); ++k) {
      if (k == mode_col) continue;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", std::strtod(rows[i][k].c_str(), nullptr));
      INFO("row " << i << ", column " << cols[k]);
      CHECK(rows[i][k] == buf);
    }
  // the impact appears twice: the rows before and after the jump share their time
  std::size_t repeated = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) repeated += rows[i][0] == rows[i - 1][0];
  CHECK(repeated == run.r.run.events.size());
}

TEST_CASE("output: summary.json holds the scenario, the errors, the events and the run's metrics", "[output]") {
  const Run& run = short_run();
  const RunMetrics mt = run_metrics(run.m, run.r, run.cert.floor);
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
  CHECK(j["budget_closure_max_rel"].get<double>() == mt.budget_closure_max_rel.value());
  CHECK(j["final_norm_e_c"].get<double>() == mt.final_norm_e_c.value());
  // the closure ratio and its floor are the certificate's (MODEL.md §8, check 1)
  CHECK(j["budget_closure_floor"].get<double>() == ratio_floor(run.r.diag, run.cert.floor));
  double worst = 0;
  for (const auto& d : run.r.diag) worst = std::max(worst, closure_ratio(d, mt.budget_closure_floor.value()));
  CHECK(mt.budget_closure_max_rel == worst);
  CHECK(*mt.budget_closure_max_rel < run.cert.closure_tol);

  // before the impact: no contact maxima (null), no impact fields (absent)
  Model early = run.m;
  early.sim.t_end = 0.1;
  Integrator integ;
  const SimulationResult r0 = simulate(early, integ);
  const json m0 = reports::summary_json(early, r0, run_metrics(early, r0, run.cert.floor))["metrics"];
  CHECK(m0["max_abs_phi_in_contact_m"].is_null());
  CHECK_FALSE(m0.contains("first_impact_time_s"));
  CHECK(m0["impacts"] == 0);
}

TEST_CASE("output: a run that fails at t = 0 writes only what it computed and reports no convergence", "[output]") {
  // q = (π/2, 0, 0): the arm stretched out, J_b singular at the start (issue: 46 fields under
  // a 58-field header, uninitialised numbers, |e_c(T)| = 0 and min V = 1e300 were written).
  Model m = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").model;
  m.init.q = VecNd::Zero(3);
  m.init.q(0) = M_PI / 2;
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.failed());
  CHECK(r.run.t_final == 0.0);
  REQUIRE_FALSE(r.diag.empty());
  for (const Diagnostics& d : r.diag) CHECK_FALSE(d.evaluated);

  const fs::path dir = fresh_dir("report_output_failed_t0");
  reports::write_trajectory_csv((dir / "trajectory.csv").string(), m, r);
  std::stringstream csv(read_file(dir / "trajectory.csv"));
  std::string header;
  REQUIRE(std::getline(csv, header));
  const std::size_t fields = reports::trajectory_columns(m).size();
  const int n = m.plant.robot.dof();
  std::size_t rows = 0;
  for (std::string line; std::getline(csv, line); ++rows) {
    INFO(line);
    CHECK(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1 == fields);
    std::vector<std::string> cells;
    std::string cell;
    for (char c : line) {
      if (c == ',') {
        cells.push_back(cell);
        cell.clear();
      } else {
        cell += c;
      }
    }
    cells.push_back(cell);
    // t, q, q̇ and the mode come from the integrator, event_side from the row times; nothing
    // else was computed
    for (std::size_t k = 0; k + 1 < cells.size(); ++k)
      CHECK(cells[k].empty() == (k > static_cast<std::size_t>(1 + 2 * n)));
    CHECK(cells.back() == "0");
    CHECK(std::stod(cells[1]) == Approx(M_PI / 2));
  }
  CHECK(rows == r.diag.size());

  const RunMetrics mt = run_metrics(m, r, kRatioFloor);
  CHECK(mt.rows_evaluated == 0);
  CHECK_FALSE(mt.final_norm_e_c.has_value());
  CHECK_FALSE(mt.min_V.has_value());
  const json s = reports::summary_json(m, r, mt);
  CHECK(s["outcome"] == "failed:kinematic_singularity");
  CHECK(s["metrics"]["final_norm_e_c"].is_null());
  CHECK(s["metrics"]["final_norm_e_e"].is_null());
  CHECK(s["metrics"]["min_V"].is_null());
  CHECK(s["metrics"]["budget_closure_max_rel"].is_null());
  CHECK(s["final"]["evaluated"] == false);
  CHECK_FALSE(s["final"].contains("norm_e_c"));
}

TEST_CASE("output: a compliant run names its contact onsets and penetration for what they are", "[output]") {
  Model m = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").model;
  m.plant.contact.kind = ContactParams::Kind::compliant;
  m.sim.t_end = kTEnd;
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE_FALSE(r.failed());
  const json j = reports::summary_json(m, r, run_metrics(m, r, kRatioFloor))["metrics"];
  CHECK(j["contact_onsets"] == 1);
  CHECK(j.contains("first_contact_time_s"));
  CHECK(j["max_penetration_m"].get<double>() > 0);
  CHECK(j.contains("max_penetration_rate_m_per_s"));
  for (const char* rigid : {"impacts", "first_impact_time_s", "max_abs_phi_in_contact_m", "max_abs_drift_in_contact"})
    CHECK_FALSE(j.contains(rigid));
}
