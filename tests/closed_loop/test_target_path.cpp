// A target on a piecewise screw path (target.motion.kind path, MODEL.md §2): g_wo(t) passes
// through its knots continuously with the exact w of each segment, the knots are clock times
// of the integrator (w jumps there), a path of equal segments is the constant twist, and the
// budget closes through r_w across the jumps.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <string>

#include "closed_loop/loop_b.hpp"
#include "closed_loop/simulate.hpp"
#include "common/study.hpp"
#include "scenario/scenario.hpp"
#include "support/closure.hpp"
#include "support/process.hpp"
#include "support/temp_dir.hpp"

using namespace vff;

namespace {

/// paper_conveyor.yaml with target.motion replaced by `motion` (a JSON object) and, if set,
/// camera keys merged and a horizon.
Model on_path(const std::string& motion, const std::string& camera = "{}", double t_end = 0) {
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_conveyor.yaml").model.echo;
  echo["target"]["motion"] = nlohmann::json::parse(motion);
  echo["camera"].update(nlohmann::json::parse(camera));
  if (t_end > 0) echo["simulation"]["t_end"] = t_end;
  return load_study_string(scenario_yaml(echo), "paper_conveyor.yaml with target.motion " + motion).model;
}

/// Along the wall (y_w) and back, turning about z on the way: w jumps at 1 s and 2 s.
const char* kBackAndForth =
    R"({"kind": "path", "knots": [[0, 0, 0, 0, 0, 0, 0], [1, 0, 0.02, 0, 0, 0, 0.05], [2, 0, -0.01, 0, 0, 0, 0]]})";

double pose_distance(const Pose<double>& a, const Pose<double>& b) { return (a.p - b.p).norm() + (a.R - b.R).norm(); }

}  // namespace

TEST_CASE("target path: g_wo passes through the knots continuously, w is each segment's exact rate", "[closed_loop][path]") {
  const Model m = on_path(kBackAndForth);
  const Target& tg = m.plant.target;
  REQUIRE(tg.motion.kind == TargetMotion::Kind::path);
  for (long k = 0; k < 3; ++k) {
    const double tk = tg.motion.knot_t[static_cast<size_t>(k)];
    // At a knot the pose is the knot's from either side; the velocity jumps.
    CHECK(pose_distance(tg.g_wo_at(tk, k), tg.g_wo * tg.motion.knot_pose[static_cast<size_t>(k)]) <= 1e-15);
    if (k > 0) CHECK(pose_distance(tg.g_wo_at(tk, k - 1), tg.g_wo_at(tk, k)) <= 1e-15);
    CHECK(tg.motion.segment(tk) == k);
  }
  CHECK((tg.w_at(0.5) - tg.w_at(1.5)).norm() >= 0.01);
  CHECK(tg.w_at(2.5).norm() == 0.0);  // at rest after the last knot
  CHECK(tg.motion.segment(-0.3) == 0);  // the first segment extends back (a delayed image)
  // w = V_wo^b = vee(g⁻¹ ġ) by central differences inside each segment and before t = 0.
  for (double t : {-0.2, 0.4, 1.3, 1.9, 2.6}) {
    const double h = 1e-6;
    const Pose<double> g = tg.g_wo_at(t), gp = tg.g_wo_at(t + h), gm = tg.g_wo_at(t - h);
    const Vec6d fd = (log_se3<double>(g.inverse() * gp) - log_se3<double>(g.inverse() * gm)) / (2 * h);
    CAPTURE(t, fd.transpose(), tg.w_at(t).transpose());
    CHECK((fd - tg.w_at(t)).norm() <= 1e-8);
  }
}

TEST_CASE("target path: equal segments are the constant twist, and the knots are clock times", "[closed_loop][path]") {
  // The conveyor's 2 cm/s along the wall as a path of 4 equal segments over its 3 s (and rest
  // after 4 s, beyond the horizon).
  const Model path = on_path(R"({"kind": "path", "knots": [[0, 0, 0, 0, 0, 0, 0], [0.8, 0, 0.016, 0, 0, 0, 0],
    [1.7, 0, 0.034, 0, 0, 0, 0], [2.5, 0, 0.05, 0, 0, 0, 0], [4, 0, 0.08, 0, 0, 0, 0]]})");
  const Model twist = load_study(VFF_SOURCE_DIR "/models/paper_conveyor.yaml").model;
  for (double t : {0.3, 1.2, 2.9}) CHECK((path.plant.target.w_at(t) - twist.plant.target.w_at(t)).norm() <= 1e-15);
  Integrator integ;
  const SimulationResult a = simulate(path, integ), b = simulate(twist, integ);
  REQUIRE(a.outcome() == "finished");
  REQUIRE(b.outcome() == "finished");
  CHECK(a.run.stats.clock_ticks == 3);  // 0.8, 1.7, 2.5 (4 is past the horizon)
  CHECK(a.run.stats.clock_restarts == 3);
  CHECK(b.run.stats.clock_ticks == 0);
  double d = 0;
  for (size_t i = 0; i < a.run.x_final.size(); ++i) d = std::max(d, std::abs(a.run.x_final[i] - b.run.x_final[i]));
  CAPTURE(d);
  CHECK(d <= 1e-7);  // the restarts at the knots only: the integrator's tolerance
  CHECK(a.run.clock_final[1] == 3);  // on the last segment at the end
}

TEST_CASE("target path: the budget closes through r_w across the jumps of w, and fails without it", "[closed_loop][path]") {
  for (const char* camera : {"{}", R"({"latency": 0.05})", R"({"rate": 30, "latency": 0.0333})"}) {
    INFO(camera);
    const SimulationResult r = test::closes_through(on_path(kBackAndForth, camera), &Diagnostics::r_w);
    // Rows on both sides of each knot: the clock's segment before and after.
    int sides = 0;
    const Trajectory& tr = r.run.traj;
    for (size_t i = 1; i < tr.rows(); ++i)
      if (tr.t[i] == tr.t[i - 1] && tr.clock[i][1] == tr.clock[i - 1][1] + 1) ++sides;
    CHECK(sides == 2);
  }
}

TEST_CASE("target path: a continuous camera with latency sees the true image of t − latency on the right segment", "[closed_loop][path]") {
  const double L = 0.05;
  const Model m = on_path(kBackAndForth, R"({"latency": 0.05})", 1.5);
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  REQUIRE(r.outcome() == "finished");
  CHECK(r.run.stats.clock_ticks == 2);  // the knot at 1 s now and, in the image, at 1.05 s
  LoopB loop(m);
  const Trajectory& tr = r.run.traj;
  int checked = 0;
  for (size_t i = 0; i < tr.rows(); ++i) {
    loop.set_clock_state(tr.clock[i]);
    const VecImg<double> f = loop.measurement(tr.t[i]);
    VecImg<double> truth;
    project_features(m.plant.camera, m.plant.target.features, m.plant.camera.g_wc.inverse() * m.plant.target.g_wo_at(tr.t[i] - L, tr.clock[i][2]), truth);
    CHECK((f - truth).cwiseAbs().maxCoeff() == 0.0);
    // The segment the delayed image is on is the one of t − latency (either side at its knot).
    const long k = tr.clock[i][2];
    CHECK((k == 0 || m.plant.target.motion.knot_t[static_cast<size_t>(k)] <= tr.t[i] - L + 1e-15));  // segment 0 extends back
    CHECK(m.plant.target.motion.segment_end(k) >= tr.t[i] - L - 1e-15);
    ++checked;
  }
  CHECK(checked > 100);
}

TEST_CASE("target path: knots from a CSV file are the inline knots, and bad knots are one-line errors", "[closed_loop][path]") {
  const test::TempDir dir("vff_path_", "knots");
  const std::string csv = dir / "path.csv";
  {
    std::ofstream o(csv);
    o << "t,p_x,p_y,p_z,theta_x,theta_y,theta_z\n0,0,0,0,0,0,0\n1, 0, 0.02, 0, 0, 0, 0.05\r\n\n2,0,-0.01,0,0,0,0\n";
  }
  const Model inline_knots = on_path(kBackAndForth);
  const Model from_file = on_path(R"({"kind": "path", "file": ")" + csv + R"("})");
  CHECK(from_file.echo["target"]["motion"] == inline_knots.echo["target"]["motion"]);  // the echo has them inline
  CHECK(from_file.plant.target.motion.knot_twist == inline_knots.plant.target.motion.knot_twist);

  const std::vector<std::pair<std::string, std::string>> bad{
      {R"({"kind": "path"})", "target.motion.knots: target.motion.kind path needs knots (or a file of them), got nothing"},
      {R"({"kind": "path", "knots": [[0, 0, 0, 0, 0, 0, 0]]})", "target.motion.knots: a path needs 2 to 100000 knots, got 1"},
      {R"({"kind": "path", "knots": [[0.5, 0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0, 0]]})", "target.motion.knots[0]: the first knot is at t = 0, got t = 0.5"},
      {R"({"kind": "path", "knots": [[0, 0, 0.1, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0, 0]]})", "target.motion.knots[0]: the first knot is the target's pose at t = 0"},
      {R"({"kind": "path", "knots": [[0, 0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0, 0]]})", "target.motion.knots[2]: knot times must increase, got t = 1 after 1"},
      {R"({"kind": "path", "knots": [[0, 0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0, 3.1]]})", "target.motion.knots[1]: turns by 3.1 rad from the knot before: at most 3"},
      {R"({"kind": "path", "knots": [[0, 0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0]]})", "target.motion.knots[1]: must be a knot [t, p_x, p_y, p_z, theta_x, theta_y, theta_z]"},
      {R"({"kind": "path", "knots": [[0, 0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0, 0]], "file": "x.csv"})", "target.motion.file: give the knots inline or in a file, not both"},
      {R"({"kind": "path", "file": "no_such_path.csv"})", "target.motion.file: no_such_path.csv: cannot open file"},
      {R"({"kind": "twist", "velocity": [0, 0, 0, 0, 0, 0], "knots": []})", "target.motion.knots: is not a key of target.motion.kind twist (path only)"},
  };
  for (const auto& [motion, message] : bad) {
    const std::string msg = test::thrown_message([&] { on_path(motion); });
    CAPTURE(motion, msg);
    CHECK(msg.find(message) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
  }
  const std::vector<std::pair<std::string, std::string>> bad_files{
      {"t,x,y\n0,0,0\n", "line 1: the header must be \"t,p_x,p_y,p_z,theta_x,theta_y,theta_z\", got \"t,x,y\""},
      {"t,p_x,p_y,p_z,theta_x,theta_y,theta_z\n0,0,0,0,0,0\n", "line 2: expected 7 fields, got 6"},
      {"t,p_x,p_y,p_z,theta_x,theta_y,theta_z\n0,0,0,0,0,0,0\n1,0,zero,0,0,0,0\n", "line 3: field p_y is not a number, got \"zero\""},
      {"t,p_x,p_y,p_z,theta_x,theta_y,theta_z\n0,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n", "line 4: knot times must increase"},
      {"", "path.csv: empty"},
  };
  for (const auto& [text, message] : bad_files) {
    {
      std::ofstream o(csv);
      o << text;
    }
    const std::string msg = test::thrown_message([&] { on_path(R"({"kind": "path", "file": ")" + csv + R"("})"); });
    CAPTURE(text, msg);
    CHECK(msg.find("target.motion.file: ") != std::string::npos);
    CHECK(msg.find(message) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
  }
}
