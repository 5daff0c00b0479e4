// The loop-(B) sweep of `vff roa sweep` (MODEL.md §9): named initial conditions, the sample
// runner and its §9 labels against direct simulations, determinism over threads with reused
// integrators, the soundness check of the estimator certificate (and that it fires on a
// too-large c*), and the roa.json summary.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/study.hpp"
#include "closed_loop/simulate.hpp"
#include "roa/estimator.hpp"
#include "roa/initial.hpp"
#include "roa/runner.hpp"
#include "roa/summary.hpp"
#include "roa_json.hpp"
#include "scenario/scenario.hpp"
#include "support/matchers.hpp"

using namespace vff;
using namespace vff::roa;
using namespace vff::test;
namespace fs = std::filesystem;

namespace {
Model paper() { return load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").model; }
/// The paper scenario's certificate.convergence_tol, the sweeps' convergence test.
double paper_convergence_tol() {
  return load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").cert.convergence_tol;
}

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

Axis axis(const std::string& name, double lo, double hi, int n) {
  Axis a;
  a.name = name;
  a.min = lo;
  a.max = hi;
  a.count = n;
  return a;
}

/// A tiny sweep of the paper scenario: three estimate angles × two distances, covering a
/// converged run (θ = π/4, the paper's), a singularity and an early (11) failure.
std::vector<Axis> tiny_axes() { return {axis("theta_ee", -M_PI / 2, M_PI / 4, 3), axis("p_ee_norm", 0.5, 1.0886, 2)}; }

SweepResult sweep(const Model& m, const std::vector<Axis>& axes, int threads, const std::string& csv) {
  LoopRunner runner(m, axes, LoopSweepOptions{}, threads);
  SweepOptions so;
  so.axes = axes;
  so.threads = threads;
  so.csv_path = csv;
  so.resume = false;
  so.progress = ProgressMode::off;
  so.extra_columns = loop_extra_columns();
  return run_sweep(so, runner.runner());
}
}  // namespace

TEST_CASE("roa: named initial conditions set g_ee(0), gains and, through the arm, g_ec(0)", "[roa][initial]") {
  const Model base = paper();
  SECTION("polar p_ee keeps the scenario's angle; theta_ee turns about the scenario's axis (z)") {
    Model m = base;
    REQUIRE(apply_initial_conditions(m, {axis("p_ee_norm", 0, 2, 2), axis("theta_ee", 0, 1, 2)}, {0.5, -0.3}).empty());
    const double angle = std::atan2(base.init.g_ee.p(1), base.init.g_ee.p(0));
    CHECK_THAT(m.init.g_ee.p(0), IsClose(0.5 * std::cos(angle), kTight));
    CHECK_THAT(m.init.g_ee.p(1), IsClose(0.5 * std::sin(angle), kTight));
    const Vec3d w = log_so3<double>(m.init.g_ee.R);
    CHECK_THAT(w(2), IsClose(-0.3, kTight));
    CHECK_THAT(w.head<2>().norm(), IsClose(0.0, kTight));
  }
  SECTION("gains: all entries, or one (1-based)") {
    Model m = base;
    REQUIRE(apply_initial_conditions(m, {axis("K_e", 1, 2, 2), axis("K_c.3", 1, 2, 2)}, {7.0, 3.0}).empty());
    CHECK(m.ctrl.gains.K_e == Vec6d::Constant(7.0));
    CHECK(m.ctrl.gains.K_c(2) == 3.0);
    CHECK(m.ctrl.gains.K_c(0) == base.ctrl.gains.K_c(0));
  }
  SECTION("theta_ec and p_ec_x move the arm so that g_d⁻¹ g_ho(q(0)) is the requested pose") {
    Model m = base;
    const Pose<double> g0 = initial_g_ec(base);
    REQUIRE(apply_initial_conditions(m, {axis("theta_ec", -2, 0, 2), axis("p_ec_x", 0, 1, 2)}, {-1.2, 0.05}).empty());
    const Pose<double> g = initial_g_ec(m);
    CHECK_THAT(g.p(0), IsClose(0.05, kConditioned));
    CHECK_THAT(g.p(1), IsClose(g0.p(1), kConditioned));
    CHECK_THAT(log_so3<double>(g.R)(2), IsClose(-1.2, kConditioned));
    CHECK((m.init.q - base.init.q).norm() > 0.01);
  }
  SECTION("an unreachable g_ec(0) is a reason, an unknown name a one-line error listing the names") {
    Model m = base;
    const std::string why = apply_initial_conditions(m, {axis("p_ec_x", 0, 5, 2), axis("p_ec_y", 0, 1, 2)}, {3.0, 0.0});
    CHECK(why.find("cannot reach") != std::string::npos);
    CHECK(m.init.q == base.init.q);
    const std::string e = validate_axis_names(base, {axis("theta_xx", 0, 1, 2)});
    CHECK(e.find("theta_xx") != std::string::npos);
    CHECK(e.find("p_ee_norm") != std::string::npos);
    CHECK(e.find('\n') == std::string::npos);
    CHECK(validate_axis_names(base, {axis("K_c.7", 0, 1, 2)}).find("K_c.7") != std::string::npos);
    CHECK_THROWS_AS(LoopRunner(base, {axis("theta_xx", 0, 1, 2), axis("theta_ee", 0, 1, 2)}, {}, 1),
                    std::invalid_argument);
  }
}

TEST_CASE("roa: each sample of a tiny sweep is the direct simulation of its scenario, labelled by §9", "[roa][runner][paper]") {
  const Model base = paper();
  const auto axes = tiny_axes();
  const fs::path dir = fs::temp_directory_path() / "vff_test_loop_sweep_direct";
  fs::create_directories(dir);
  const SweepResult r = sweep(base, axes, 2, (dir / "samples.csv").string());
  REQUIRE(r.samples.size() == 6);
  LoopRunner probe(base, axes, {}, 1);
  std::map<std::string, int> seen;
  for (const Sample& s : r.samples) {
    const Model m = probe.sample_model(s.x);
    Integrator integ;
    const SimulationResult d = simulate(m, integ, false);
    INFO("sample " << s.index << " label " << s.result.label);
    CHECK(s.result.extra.at("t_final_s") == d.run.t_final);
    CHECK(s.result.E_ee0 == energy(m.init.g_ee));
    CHECK(s.result.V0 == d.initial.V);
    CHECK(s.result.events == static_cast<int>(d.run.events.size()));
    // not computed (NaN) in both where the loop cannot be evaluated at the final state
    const double e_c_T = d.final.e_c.norm();
    CHECK((s.result.extra.at("norm_e_c_T") == e_c_T || (std::isnan(e_c_T) && std::isnan(s.result.extra.at("norm_e_c_T")))));
    if (d.failed()) CHECK(s.result.label == outcome_label(d.run));
    else CHECK(s.result.label.rfind("converged", 0) == 0);
    ++seen[s.result.label];
  }
  // The paper's start (θ = π/4, |p| = 1.0886) converges.
  CHECK(r.samples[5].result.label == "converged");
  CHECK(std::isfinite(r.samples[5].result.t_converge));
  CHECK(seen.size() >= 2);
  fs::remove_all(dir);
}

TEST_CASE("roa: the loop-(B) sweep's samples.csv is byte-identical for 1 and 2 threads", "[roa][determinism][paper]") {
  const Model base = paper();
  const auto axes = tiny_axes();
  const fs::path dir = fs::temp_directory_path() / "vff_test_loop_sweep_threads";
  fs::create_directories(dir);
  sweep(base, axes, 1, (dir / "one.csv").string());
  sweep(base, axes, 2, (dir / "two.csv").string());
  const std::string a = slurp((dir / "one.csv").string()), b = slurp((dir / "two.csv").string());
  CHECK(a.size() > 500);
  CHECK(a == b);
  fs::remove_all(dir);
}

TEST_CASE("roa: soundness holds at the estimated c* and fires on a deliberately too-large one", "[roa][soundness][paper]") {
  const Model base = paper();
  // Estimates from the identity out to beyond π/2 at a small distance: inside c* = 0.079
  // only the first; at c* = 10 the wide angles too, where |ê_R| leaves 1 and E rises.
  const std::vector<Axis> axes = {axis("theta_ee", 0, 2.6, 6), axis("p_ee_norm", 0.05, 0.3, 2)};
  const fs::path dir = fs::temp_directory_path() / "vff_test_loop_sweep_sound";
  fs::create_directories(dir);
  const SweepResult r = sweep(base, axes, 2, (dir / "samples.csv").string());
  const double c_star = estimate_c_star(base).c_star;
  const Soundness ok = check_soundness(r.samples, c_star, base.sim.t_end, paper_convergence_tol());
  CHECK(ok.inside >= 2);
  CHECK(ok.sound());
  const Soundness bad = check_soundness(r.samples, 10.0, base.sim.t_end, paper_convergence_tol());
  CHECK(bad.inside == 12);
  REQUIRE_FALSE(bad.sound());
  // Among them the wide angles that leave |ê_R| ≤ 1 (which sample comes first depends on the
  // rounding at the domain's edge θ ≈ π/2, where a run may also end as failed:integrator_failure).
  CHECK(std::any_of(bad.violations.begin(), bad.violations.end(),
                    [](const auto& v) { return v.what.find("|ê_R|") != std::string::npos; }));
  // A synthetic row whose E rises beyond the tolerance is a violation, one within it is not.
  Sample s = r.samples.front();
  s.result.extra["E_ee_rise"] = 10 * rise_tolerance(s.result.E_ee0);
  CHECK_FALSE(check_soundness({s}, c_star, base.sim.t_end, paper_convergence_tol()).sound());
  s.result.extra["E_ee_rise"] = 0.5 * rise_tolerance(s.result.E_ee0);
  CHECK(check_soundness({s}, c_star, base.sim.t_end, paper_convergence_tol()).sound());
  // The summary carries the verdict, the regions and the ratio; roa.json writes them.
  SweepSummaryInputs in;
  in.base = &base;
  in.axes = axes;
  in.samples = r.samples;
  in.level = {10.0, "--c-star", std::nullopt, std::nullopt};
  in.tol = paper_convergence_tol();
  in.output_dt = 0.01;
  const SweepSummary sum = summarise_sweep(in);
  CHECK_FALSE(sum.soundness.sound());
  CHECK(sum.samples.size() == 12);
  CHECK(sum.regions.certified.measure() > 0);
  const nlohmann::json doc = vff::reports::sweep_json(sum);
  CHECK(doc["schema"] == "vff.roa/1");
  CHECK(doc["soundness"]["sound"] == false);
  CHECK(doc["samples"] == 12);
  CHECK(doc["regions"]["certified"]["measure"].get<double>() > 0);
  CHECK(doc["map"]["label"].size() == 12);
  fs::remove_all(dir);
}

TEST_CASE("roa: variants compare sample by sample on the converged label", "[roa][compare]") {
  auto summary = [](const std::string& variant, const std::vector<std::string>& labels) {
    SweepSummary s;
    s.variant = variant;
    for (size_t i = 0; i < labels.size(); ++i) {
      Sample x;
      x.index = static_cast<std::int64_t>(i);
      x.result.label = labels[i];
      s.samples.push_back(x);
    }
    return s;
  };
  const SweepSummary main = summary("", {"converged", "converged", "not_converged", "failed:zeno"});
  const SweepSummary var = summary("k=v", {"converged", "converged_outside_domain", "converged", "failed:zeno"});
  const std::vector<SweepComparison> c = compare_sweeps(main, {var});
  REQUIRE(c.size() == 1);
  CHECK(c[0].variant == "k=v");
  CHECK(c[0].both == 1);
  CHECK(c[0].main_only == 1);      // converged_outside_domain is not converged
  CHECK(c[0].variant_only == 1);
}

