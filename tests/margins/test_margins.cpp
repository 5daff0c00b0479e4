// Robustness margins (analysis/margins): what each parameter changes in the scenario, the
// search's brackets on synthetic criteria with known thresholds (monotone, non-monotone,
// failing at the start), a known-answer case on a real run (the horizon against the first
// impact), the static target's insensitivity to latency, and the same result on 1 and 2 threads.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include "closed_loop/metrics.hpp"
#include "closed_loop/simulate.hpp"
#include "common/study.hpp"
#include "margins/margins.hpp"
#include "margins_json.hpp"
#include "support/process.hpp"
#include "support/schema.hpp"

using namespace vff;
using namespace vff::margins;
namespace fs = std::filesystem;

namespace {
Study paper(const std::string& file = "paper_fig4.yaml") {
  return load_study(std::string(VFF_SOURCE_DIR) + "/models/" + file);
}

std::vector<ParameterMargin> params_of(std::initializer_list<ParameterRange> ranges) {
  std::vector<ParameterMargin> out;
  for (const ParameterRange& r : ranges) {
    ParameterMargin pm;
    pm.info.name = r.name;
    pm.range = r;
    out.push_back(pm);
  }
  return out;
}

/// A synthetic criterion: passes where pass(v) holds, its metric v itself.
Evaluator synthetic(std::function<bool(const std::string&, double)> pass) {
  return [pass](const ParameterRange& r, double v, int) {
    Evaluation e;
    e.pass = pass(r.name, v);
    e.label = e.pass ? "converged" : "not_converged";
    e.metric = v;
    return e;
  };
}

}  // namespace

TEST_CASE("margins: parameters edit the scenario's keys and the controller's calibration", "[margins]") {
  const Study st = paper("paper_fig4_camera.yaml");
  const Study lat = apply_parameter(st, "camera.latency", 0.05);
  CHECK(lat.model.plant.camera.sampling.latency == 0.05);
  CHECK(lat.model.ctrl.camera.fx == st.model.ctrl.camera.fx);

  const Study foc = apply_parameter(st, "focal_error", 0.1);
  CHECK(foc.model.ctrl.camera.fx == Approx(st.model.plant.camera.fx * 1.1).epsilon(1e-15));
  CHECK(foc.model.ctrl.camera.fy == Approx(st.model.plant.camera.fy * 1.1).epsilon(1e-15));
  CHECK(foc.model.ctrl.camera.cx == st.model.plant.camera.cx);
  CHECK(foc.model.plant.camera.fx == st.model.plant.camera.fx);  // the plant's camera is untouched

  const Study ang = apply_parameter(st, "camera_angle_error", 0.2);
  const Mat3d dR = st.model.plant.camera.g_wc.R.transpose() * ang.model.ctrl.camera.g_wc.R;
  CHECK((dR - exp_so3<double>(Vec3d(0.2, 0, 0))).norm() < 1e-14);
  CHECK((ang.model.ctrl.camera.g_wc.p - st.model.plant.camera.g_wc.p).norm() == 0);

  const Study pos = apply_parameter(st, "camera_position_error", 0.03);
  const Vec3d dp = pos.model.ctrl.camera.g_wc.p - st.model.plant.camera.g_wc.p;
  CHECK((dp - 0.03 * st.model.plant.camera.g_wc.R.col(0)).norm() < 1e-15);

  const Study mass = apply_parameter(st, "mass_error", 0.2);
  for (size_t i = 0; i < mass.model.ctrl.robot.joints.size(); ++i)
    CHECK(mass.model.ctrl.robot.joints[i].mass == Approx(1.2 * st.model.plant.robot.joints[i].mass).epsilon(1e-15));

  const Study conv = paper("paper_conveyor.yaml");
  const ParameterInfo sp = parameter_info(conv, "target_speed");
  CHECK(sp.nominal == Approx(0.02).epsilon(1e-15));
  const Study fast = apply_parameter(conv, "target_speed", 0.1);
  CHECK(fast.model.plant.target.motion.xi.head<3>().norm() == Approx(0.1).epsilon(1e-14));
}

TEST_CASE("margins: a parameter that is not one number, unknown or impossible is refused in one line", "[margins]") {
  const Study st = paper();
  CHECK_THAT(vff::test::thrown_message([&] { parameter_info(st, "camera.latncy"); }),
             Catch::Contains("camera.latncy: unknown parameter"));
  CHECK_THAT(vff::test::thrown_message([&] { parameter_info(st, "camera.p_wc"); }), Catch::Contains("is not a numeric key"));
  CHECK_THAT(vff::test::thrown_message([&] { parameter_info(st, "controller.fault"); }), Catch::Contains("is not a numeric key"));
  CHECK_THAT(vff::test::thrown_message([&] { parameter_info(st, "target_speed"); }), Catch::Contains("needs target.motion.kind twist"));
  CHECK_THAT(vff::test::thrown_message([&] { apply_parameter(st, "camera.latency", -1); }), Catch::Contains("camera.latency"));
  CHECK_THAT(vff::test::thrown_message([&] { parse_range("camera.rate", "10:0:log"); }), Catch::Contains("log spacing needs"));
  CHECK_THAT(vff::test::thrown_message([&] { parse_range("x", "1:1"); }), Catch::Contains("must differ"));
  CHECK_THAT(vff::test::thrown_message([&] { parse_range("x", "0:nan"); }), Catch::Contains("TO must be a finite number"));
  for (const std::string& e : {vff::test::thrown_message([&] { parameter_info(st, "nope"); }), vff::test::thrown_message([&] { parse_range("x", "1"); })})
    CHECK(e.find('\n') == std::string::npos);
}

TEST_CASE("margins: the bracket holds a known threshold, in either direction and spacing", "[margins]") {
  MarginOptions o;
  o.scan = 9;
  o.bisections = 10;
  auto ps = params_of({{"up", 0, 1, Spacing::linear}, {"down", 1000, 2, Spacing::log}, {"never", 0, 1, Spacing::linear}});
  search_margins(ps, o, 2, synthetic([](const std::string& n, double v) {
                   if (n == "up") return v <= 0.3141;
                   if (n == "down") return v >= 37.5;
                   return true;
                 }));
  REQUIRE(ps[0].status == MarginStatus::bracketed);
  CHECK(*ps[0].margin <= 0.3141);
  CHECK(*ps[0].first_failing > 0.3141);
  CHECK(*ps[0].first_failing - *ps[0].margin <= 1.0 / 8 / 1024 * (1 + 1e-12));
  REQUIRE(ps[1].status == MarginStatus::bracketed);
  CHECK(*ps[1].margin >= 37.5);
  CHECK(*ps[1].first_failing < 37.5);
  CHECK(std::log(*ps[1].margin / *ps[1].first_failing) <= std::log(500.0) / 8 / 1024 * (1 + 1e-9));
  CHECK(ps[2].status == MarginStatus::passes_whole_range);
  CHECK(*ps[2].margin == 1);
  CHECK(ps[2].evaluations.size() == 9);
  // evaluations run from `from` towards `to`
  for (size_t i = 1; i < ps[1].evaluations.size(); ++i) CHECK(ps[1].evaluations[i].value < ps[1].evaluations[i - 1].value);
  CHECK(ps[0].failing() != nullptr);
  CHECK(ps[0].failing()->value == *ps[0].first_failing);
}

TEST_CASE("margins: a criterion that fails at the start or passes again is reported so", "[margins]") {
  MarginOptions o;
  o.scan = 5;
  o.bisections = 3;
  auto ps = params_of({{"start", 0, 1, Spacing::linear}, {"gap", 0, 1, Spacing::linear}});
  search_margins(ps, o, 1, synthetic([](const std::string& n, double v) {
                   if (n == "start") return v > 0.1;
                   return v < 0.3 || v > 0.6;  // fails on (0.3, 0.6): 0.75 and 1 pass again
                 }));
  CHECK(ps[0].status == MarginStatus::fails_at_start);
  CHECK(!ps[0].margin);
  CHECK(*ps[0].first_failing == 0);
  CHECK(ps[0].evaluations.size() == 5);  // no bisection without a passing start
  REQUIRE(ps[1].status == MarginStatus::bracketed);
  CHECK(ps[1].passes_again_at == std::vector<double>{0.75, 1.0});
  CHECK(*ps[1].margin < 0.3);
  CHECK(*ps[1].first_failing > 0.3);
}

TEST_CASE("margins: the horizon's margin brackets the first impact (contact criterion, a real run)", "[margins]") {
  const Study st = paper();
  Integrator integ;
  Model m = st.model;
  m.sim.output_dt = 0.01;
  const SimulationResult r = simulate(m, integ);
  const auto t_impact = run_metrics(m, r, st.cert.floor).first_impact_time_s;
  REQUIRE(t_impact);
  MarginOptions o;
  o.criterion = Criterion::contact;
  o.scan = 5;
  o.bisections = 6;
  o.threads = 2;
  const MarginsResult res = find_margins(st, {{"simulation.t_end", 3, 0.05, Spacing::linear}}, o);
  const ParameterMargin& p = res.parameters.at(0);
  REQUIRE(p.status == MarginStatus::bracketed);
  CHECK(*p.margin >= *t_impact);  // still touched the wall by T = margin
  CHECK(*p.first_failing < *t_impact);
  CHECK(*p.margin - *p.first_failing <= (3 - 0.05) / 4 / 64 * (1 + 1e-12));
  CHECK(p.failing()->label == "no_contact");
  CHECK(res.all_start_pass);
}

TEST_CASE("margins: latency changes nothing on a static target, and 1 and 2 threads agree", "[margins]") {
  const Study st = paper();
  MarginOptions o;
  o.scan = 3;
  o.bisections = 2;
  o.tol = 1e-6;
  const std::vector<ParameterRange> ranges{{"camera.latency", 0, 0.2, Spacing::linear},
                                           {"focal_error", 0, 0.6, Spacing::linear}};
  o.threads = 1;
  const MarginsResult one = find_margins(st, ranges, o);
  o.threads = 2;
  const MarginsResult two = find_margins(st, ranges, o);
  nlohmann::json a = reports::margins_json(one), b = reports::margins_json(two);
  a.erase("timing");
  b.erase("timing");
  CHECK(a == b);
  const ParameterMargin& lat = one.parameters[0];
  CHECK(lat.status == MarginStatus::passes_whole_range);
  for (const Evaluation& e : lat.evaluations) CHECK(e.metric == lat.evaluations[0].metric);  // bit for bit
  // The focal error biases the estimate: the loop converges to the wrong pose, so the
  // convergence criterion fails somewhere in (0, 0.6] and the failure is named.
  const ParameterMargin& foc = one.parameters[1];
  CHECK(foc.status == MarginStatus::bracketed);
  REQUIRE(foc.failing());
  CHECK(!foc.failing()->label.empty());
  CHECK(!foc.failing()->reason.empty());
}

TEST_CASE("margins: the certificate criterion names the failing check", "[margins]") {
  const Study st = paper();
  MarginOptions o;
  o.criterion = Criterion::certificate;
  o.checks = {CheckId::convergence};
  o.scan = 2;
  o.bisections = 0;
  const MarginsResult res = find_margins(st, {{"simulation.t_end", 3, 0.2, Spacing::linear}}, o);
  const ParameterMargin& p = res.parameters.at(0);
  REQUIRE(p.status == MarginStatus::bracketed);
  REQUIRE(p.failing());
  CHECK(p.failing()->label == "certificate_failed");
  CHECK_THAT(p.failing()->reason, Catch::StartsWith("convergence fail"));
  CHECK(p.failing()->metric == 1);
  CHECK(p.evaluations.front().label == "certificate_passed");
}

TEST_CASE("margins: margins.json validates against its schema, broken documents do not", "[margins][schema]") {
  const fs::path dir = vff::test::fresh_dir("margins_schema");
  if (!fs::exists(vff::test::kPython)) return vff::test::skip(std::string(vff::test::kPython) + " not installed");
  MarginOptions o;
  o.criterion = Criterion::contact;
  o.scan = 3;
  o.bisections = 1;
  const nlohmann::json good =
      reports::margins_json(find_margins(paper(), {{"simulation.t_end", 3, 0.1, Spacing::linear},
                                                    {"contact.restitution", 0, 1, Spacing::linear}},
                                         o));
  std::vector<std::pair<std::string, nlohmann::json>> docs = {{"good", good}};
  const auto broken = [&](const char* tag) -> nlohmann::json& {
    docs.emplace_back(tag, good);
    return docs.back().second;
  };
  broken("claim_proven")["claim"] = "proven: the margin";
  broken("status_maybe")["parameters"][0]["status"] = "maybe";
  broken("label_free_text")["parameters"][0]["evaluations"][0]["label"] = "crashed";
  broken("residual_unknown")["parameters"][0]["evaluations"][1]["growing_residual"] = "r_magic";
  broken("no_timing").erase("timing");
  broken("negative_integral")["parameters"][0]["evaluations"][0]["residual_integrals"]["r_est"] = -1;
  std::vector<vff::test::Validation> results;
  const int status =
      vff::test::validate_all(dir, std::string(VFF_SOURCE_DIR) + "/reports/schema/margins.schema.json", docs, results);
  if (status == vff::test::kSchemaNoModule) return vff::test::skip("python3-jsonschema not installed");
  REQUIRE(status == 0);
  REQUIRE(results.size() == docs.size());
  CHECK(results[0].valid);
  INFO(results[0].output);
  for (size_t i = 1; i < docs.size(); ++i) {
    INFO(docs[i].first << ": " << results[i].output);
    CHECK_FALSE(results[i].valid);
  }
}
