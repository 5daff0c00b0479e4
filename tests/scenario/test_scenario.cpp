// Scenario loader (src/scenario): the model files, the paper numbers of MODEL.md §11, the
// f_n_d ↔ λ_d conversion of §5, one exact message per kind of bad input, default filling and
// the echo round trip.
//
// Model files are read here and handed to load_scenario_string under their repository-
// relative names, so that no message or echo carries a path of the build machine.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "common/study.hpp"
#include "scenario/scenario_helpers.hpp"
#include "scenario/scenario.hpp"

namespace {

using vff::test::error_of;
using vff::test::key_paths;
using vff::test::kModelFiles;
using vff::test::kRichScenario;
using vff::test::load;
using vff::test::load_file;
using vff::test::read_text;

using vff::Model;
using vff::ScenarioError;
using vff::Vec3d;
using vff::VecNd;
using json = nlohmann::json;

constexpr double kExactRot = 1e-15;     // Rx(π) from [pi, 0, 0]: sin π ≈ 1.2e-16 off the axes
constexpr double kTight = 1e-12;        // values written in the file, after simple arithmetic
constexpr double kGradNormTol = 1e-4;   // MODEL.md §5 states |∇φ| = 0.1358 (4 decimals)
constexpr double kOneDecimal = 0.05;    // MODEL.md §5 states 36.8 N, 54.8 N (1 decimal)
constexpr double kOnSurface = 1e-15;    // φ(q0) of paper_model_a.yaml (written to 17 digits)
constexpr double kPaperGradNorm = 0.1358;
constexpr double kPaperForce = 36.8;
constexpr double kOtherBranchForce = 54.8;
constexpr double kPi = std::numbers::pi;


/// The echo without the keys that name a scenario rather than describe it.
json physics_of(json e) {
  e.erase("name");
  e.erase("description");
  e.erase("tuning");  // what `vff tune` optimises, not the physics (absent unless given)
  return e;
}


}  // namespace

TEST_CASE("scenario: the three model files load", "[scenario]") {
  for (const auto& rel : kModelFiles) {
    INFO(rel);
    Model m;
    REQUIRE_NOTHROW(m = load_file(rel));
    CHECK(m.source == rel);
    CHECK(m.plant.robot.dof() == 3);
    CHECK(m.same_robot);
  }
  CHECK(load_file("models/paper_fig4.yaml").name == "paper_fig4");
  CHECK(load_file("models/paper_text_estimate.yaml").name == "paper_text_estimate");
  const Model a = load_file("models/paper_model_a.yaml");
  CHECK(a.name == "paper_model_a");
  CHECK(a.sim.loop == vff::LoopKind::A);

  // load_scenario reads the same file as load_file does
  const Model direct = vff::load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").model;
  CHECK(direct.echo == load_file("models/paper_fig4.yaml").echo);
}

TEST_CASE("scenario: paper_fig4 is the scenario of MODEL.md §11", "[scenario]") {
  const Model m = load_file("models/paper_fig4.yaml");
  const vff::Chain& r = m.plant.robot;

  // links 0.2, 0.2, 0.1 m along x, axes along z, masses 1, 1, 0.5 kg
  REQUIRE(r.dof() == 3);
  CHECK(r.joints[1].offset.isApprox(Vec3d(0.2, 0, 0), kTight));
  CHECK(r.joints[2].offset.isApprox(Vec3d(0.2, 0, 0), kTight));
  CHECK(r.tip.isApprox(Vec3d(0.1, 0, 0), kTight));
  for (const auto& j : r.joints) CHECK(j.axis == Vec3d(0, 0, 1));
  CHECK(r.joints[0].mass == 1.0);
  CHECK(r.joints[1].mass == 1.0);
  CHECK(r.joints[2].mass == 0.5);
  CHECK(r.gravity == Vec3d(0, 0, -9.81));

  // q(0) = (−π/2, π/2, π/2), q̇(0) = 0
  REQUIRE(m.init.q.size() == 3);
  CHECK(m.init.q(0) == -kPi / 2);
  CHECK(m.init.q(1) == kPi / 2);
  CHECK(m.init.q(2) == kPi / 2);
  CHECK(m.init.qd.isZero(0.0));
  CHECK(m.init.F_e == 0.0);

  // gains
  CHECK(m.ctrl.gains.K_s == VecNd::Constant(3, 10.0));
  CHECK(m.ctrl.gains.k_F == 25.0);
  CHECK(m.ctrl.gains.alpha == 1.0);
  vff::Vec6d K_c;
  K_c << 40, 40, 20, 20, 20, 40;
  CHECK(m.ctrl.gains.K_c == K_c);
  CHECK(m.ctrl.gains.K_e == vff::Vec6d::Constant(50.0));
  CHECK(m.ctrl.lambda_d == 5.0);

  // camera above the target, R_wc = Rx(π)
  CHECK(m.plant.camera.g_wc.p.isApprox(Vec3d(0.47, 0.05, 1.0), kTight));
  const vff::Mat3d Rx_pi = Vec3d(1, -1, -1).asDiagonal();
  CHECK((m.plant.camera.g_wc.R - Rx_pi).cwiseAbs().maxCoeff() <= kExactRot);
  CHECK((m.plant.camera.fx == 1.0 && m.plant.camera.fy == 1.0));

  // target, features (±0.03, ±0.03, 0)
  CHECK(m.plant.target.g_wo.p.isApprox(Vec3d(0.47, 0.05, 0), kTight));
  CHECK(m.plant.target.g_wo.R == vff::Mat3d::Identity());
  REQUIRE(m.plant.target.features.size() == 4);
  for (const auto& s : m.plant.target.features) {
    CHECK(std::abs(std::abs(s.x()) - 0.03) <= kTight);
    CHECK(std::abs(std::abs(s.y()) - 0.03) <= kTight);
    CHECK(s.z() == 0.0);
  }

  // g_d = ((0.03, 0, 0), I); the plane x_w = 0.44 with n = (−1, 0, 0)
  CHECK(m.ctrl.g_d.p.isApprox(Vec3d(0.03, 0, 0), kTight));
  CHECK(m.ctrl.g_d.R == vff::Mat3d::Identity());
  CHECK(m.plant.surface.n == Vec3d(-1, 0, 0));
  const double phi_on_plane = m.plant.surface.n.dot(Vec3d(0.44, 0.05, 0)) - m.plant.surface.d;
  CHECK(std::abs(phi_on_plane) <= kTight);
  CHECK(m.plant.contact.kind == vff::ContactParams::Kind::rigid);

  // g_ee(0) = ((0.53, −0.95, 0), Rz(π/4))
  CHECK(m.init.g_ee.p.isApprox(Vec3d(0.53, -0.95, 0), kTight));
  CHECK(m.init.g_ee.R.isApprox(vff::Mat3d(Eigen::AngleAxisd(kPi / 4, Vec3d::UnitZ())), kTight));

  // the checks MODEL.md §11 derives from the table: p_ho(0), ξθ_ho(0), p_ec(0)
  const vff::Pose<double> g_wh = vff::hand_pose<double>(r, m.init.q);
  const vff::Pose<double> g_ho = g_wh.inverse() * m.plant.target.g_wo;
  CHECK(g_ho.p.isApprox(Vec3d(0.15, -0.27, 0), kTight));
  CHECK((vff::log_so3<double>(g_ho.R) - Vec3d(0, 0, -kPi / 2)).norm() <= kTight);
  CHECK((m.ctrl.g_d.inverse() * g_ho).p.isApprox(Vec3d(0.12, -0.27, 0), kTight));

  CHECK(m.sim.loop == vff::LoopKind::B);
  CHECK(m.sim.t_end == 3.0);
  CHECK(m.sim.method == vff::Method::bdf);
}

TEST_CASE("scenario: paper_text_estimate differs from paper_fig4 only in p_ee(0)", "[scenario]") {
  const Model fig4 = load_file("models/paper_fig4.yaml");
  const Model text = load_file("models/paper_text_estimate.yaml");
  CHECK(text.init.g_ee.p.isApprox(Vec3d(0.53, 0.95, 0), kTight));
  json a = physics_of(fig4.echo), b = physics_of(text.echo);
  CHECK(a != b);
  a["initial"].erase("p_ee");
  b["initial"].erase("p_ee");
  CHECK(a == b);
}

TEST_CASE("scenario: paper_model_a starts on the constraint", "[scenario]") {
  const Model m = load_file("models/paper_model_a.yaml");
  const auto kin = vff::forward_kinematics<double>(m.plant.robot, m.init.q);
  const auto cg = vff::constraint_geometry<double>(m.plant.surface, kin);
  CHECK(std::abs(cg.phi) <= kOnSurface);
  CHECK(std::abs(cg.J_phi.dot(m.init.s) + m.ctrl.gains.alpha * m.init.F_e) <= kTight);
  CHECK(m.init.q(1) > 0);  // the elbow branch of the paper's q(0) (q2 = π/2 > 0)
  const double hand_angle = m.init.q.sum();
  CHECK(std::abs(hand_angle - (-0.6)) <= kTight);
  CHECK(std::abs(kin.g_wh.p.y() - (-0.12)) <= kTight);
  CHECK(m.sim.loop == vff::LoopKind::A);
}

TEST_CASE("scenario: f_n_d and lambda_d through |grad phi| at the goal (MODEL.md §5)", "[scenario]") {
  const Model m = load_file("models/paper_fig4.yaml");
  CHECK(std::abs(m.ctrl.goal_grad_norm - kPaperGradNorm) <= kGradNormTol);
  const double f_n = m.ctrl.lambda_d / m.ctrl.goal_grad_norm;
  CHECK(std::abs(f_n - kPaperForce) <= kOneDecimal);
  CHECK(m.echo["derived"]["f_n_d_equivalent"].get<double>() == f_n);
  CHECK(std::abs(m.echo["derived"]["phi_goal"].get<double>()) <= kTight);  // the goal lies on the plane

  // the goal configuration puts the hand at g_wo g_d⁻¹
  VecNd q_goal(3);
  for (int i = 0; i < 3; ++i) q_goal(i) = m.echo["derived"]["q_goal"][i].get<double>();
  const vff::Pose<double> g_goal = m.plant.target.g_wo * m.ctrl.g_d.inverse();
  const vff::Pose<double> g_wh = vff::hand_pose<double>(m.ctrl.robot, q_goal);
  CHECK((g_wh.p - g_goal.p).norm() <= kTight);
  CHECK((g_wh.R - g_goal.R).norm() <= kTight);

  // a set point in Newtons becomes λ_d = f_n_d |∇φ|
  const Model f = load("controller:\n  f_n_d: 36.8\n");
  CHECK(std::abs(f.ctrl.lambda_d - kPaperForce * m.ctrl.goal_grad_norm) <= kTight);
  CHECK(std::abs(f.ctrl.lambda_d - 5.0) <= kOneDecimal * kPaperGradNorm);
  CHECK(f.echo["controller"]["lambda_d"].get<double>() == f.ctrl.lambda_d);
  CHECK_FALSE(f.echo["controller"].contains("f_n_d"));

  // the mirrored start selects the other elbow branch: 54.8 N for λ_d = 5
  const Model other = load("initial:\n  q: [pi/2, -pi/2, -pi/2]\n");
  CHECK(std::abs(other.ctrl.lambda_d / other.ctrl.goal_grad_norm - kOtherBranchForce) <= kOneDecimal);

  // giving both is an error
  CHECK(error_of("controller:\n  lambda_d: 5\n  f_n_d: 36.8\n") ==
        "bad.yaml: controller.f_n_d: give either lambda_d or f_n_d, not both, got 36.8");
}

TEST_CASE("scenario: bad scenarios fail with one exact message each", "[scenario]") {
  const std::string on_surface_q =
      "  q: [-0.60899439483174411, 0.86618458130428977, -0.85719018647254563]\n";
  struct Bad {
    std::string yaml, message;
  };
  const std::vector<Bad> cases{
      {"gains: 1\n", "bad.yaml: gains: unknown key"},
      {"controller:\n  gain_x: 3\n", "bad.yaml: controller.gain_x: unknown key"},
      {"controller:\n  model:\n    length: [0.2, 0.2, 0.1]\n", "bad.yaml: controller.model.length: unknown key"},
      {"controller:\n  k_F: fast\n", "bad.yaml: controller.k_F: must be a number (or [-][a*]pi[/b]), got fast"},
      {"target:\n  p_wo: 0.47\n", "bad.yaml: target.p_wo: must be a list of 3 numbers, got 0.47"},
      {"camera: [1, 2]\n", "bad.yaml: camera: must be a mapping of keys, got [1, 2]"},
      {"controller:\n  K_c: [40, 40, -3, 20, 20, 40]\n", "bad.yaml: controller.K_c[2]: must be > 0, got -3"},
      {"controller:\n  K_e: -pi\n", "bad.yaml: controller.K_e: must be > 0, got -pi"},
      {"controller:\n  K_s: [10, 10]\n",
       "bad.yaml: controller.K_s: must be a number or a list of 3 numbers, got [10, 10]"},
      {"target:\n  features: [[0.03, 0.03, 0], [-0.03, 0.03, 0]]\n",
       "bad.yaml: target.features: must have 3 to 16 points, got 2"},
      {"target:\n  features: [[0, 0, 0], [0.01, 0, 0], [0.02, 0, 0]]\n",
       "bad.yaml: target.features: must not all lie on one line, got [[0, 0, 0], [0.01, 0, 0], [0.02, 0, 0]]"},
      {"contact:\n  normal: [0, 0, 0]\n", "bad.yaml: contact.normal: must be a non-zero vector, got [0, 0, 0]"},
      {"contact:\n  normal: [-2, 0, 0]\n",
       "bad.yaml: contact.normal: must be a unit vector (| |v| - 1 | <= 1e-9), got [-2, 0, 0]"},
      {"camera:\n  quat_wc: [0, 1, 0, 0.1]\n",
       "bad.yaml: camera.quat_wc: must be a unit quaternion [w, x, y, z] (| |q| - 1 | <= 1e-9), got [0, 1, 0, 0.1]"},
      {"camera:\n  xi_theta_wc: [pi, 0, 0]\n  quat_wc: [0, 1, 0, 0]\n",
       "bad.yaml: camera.quat_wc: give either xi_theta_wc or quat_wc, not both, got [0, 1, 0, 0]"},
      {"simulation:\n  method: rk4\n", "bad.yaml: simulation.method: must be one of bdf, adams, got rk4"},
      {"contact:\n  model: soft\n", "bad.yaml: contact.model: must be one of rigid, compliant, got soft"},
      {"initial:\n  q: [0, 0]\n", "bad.yaml: initial.q: must be a list of 3 numbers (one per joint), got [0, 0]"},
      {"robot:\n  masses: [1, 1]\n",
       "bad.yaml: robot.masses: must be a list of 3 numbers (one per link of robot.lengths), got [1, 1]"},
      {"robot:\n  lengths: [0.3, 0.3]\n",
       "bad.yaml: robot.masses: must be given when robot.lengths does not have 3 entries, got nothing"},
      {"controller:\n  lambda_d: 5\n  f_n_d: 36.8\n",
       "bad.yaml: controller.f_n_d: give either lambda_d or f_n_d, not both, got 36.8"},
      {"initial:\n  q: [-pi/2, 2pi, pi/2]\n",
       "bad.yaml: initial.q[1]: must be a number (or [-][a*]pi[/b]), got 2pi"},
      {"initial:\n  q: [-pi/2, pi*2, pi/2]\n",
       "bad.yaml: initial.q[1]: must be a number (or [-][a*]pi[/b]), got pi*2"},
      {"initial:\n  F_e: .inf\n", "bad.yaml: initial.F_e: must be a number (or [-][a*]pi[/b]), got .inf"},
      {"simulation:\n  model: A\n",
       "bad.yaml: initial.q: must put the hand on the contact surface for simulation.model A (|phi(q0)| <= 1e-9 m), "
       "got phi(q0) = 0.24 m"},
      {"simulation:\n  model: A\ninitial:\n" + on_surface_q + "  F_e: 0.5\n",
       "bad.yaml: initial.s: must satisfy J_phi^T s = -alpha F_e for simulation.model A (to 1e-9), got J_phi^T s + "
       "alpha F_e = 0.5"},
      {"initial:\n  s: [0, 0, 0]\n", "bad.yaml: initial.s: only used by simulation.model A"},
      {"simulation:\n  model: A\ninitial:\n" + on_surface_q + "  qd: [0, 0, 0]\n",
       "bad.yaml: initial.qd: only used by simulation.model B"},
      {"initial:\n  q: [0, 0, 0]\n",
       "bad.yaml: initial.q: must not put the hand inside the rigid surface (phi(q0) >= -1e-9 m), got phi(q0) = -0.06 m"},
      {"controller:\n  p_d: [0.03, 0, 0.1]\n",
       "bad.yaml: controller.p_d: the goal hand pose g_wo g_d^-1 is not reachable from initial.q (inverse kinematics "
       "residual 0.1), got [0.03, 0, 0.1]"},
      {"contact:\n  restitution: 1.5\n", "bad.yaml: contact.restitution: must be in [0, 1], got 1.5"},
      {"contact:\n  max_events: 2.5\n", "bad.yaml: contact.max_events: must be an integer >= 1, got 2.5"},
      {"contact:\n  integrate_impulse: yes\n", "bad.yaml: contact.integrate_impulse: must be true or false, got yes"},
      {"simulation:\n  rtol: 0.1\n", "bad.yaml: simulation.rtol: must be in (0, 0.01], got 0.1"},
      {"simulation:\n  t_end: 1\n  output_dt: 2\n",
       "bad.yaml: simulation.output_dt: must be <= simulation.t_end (1), got 2"},
      {"controller:\n  k_F: 1\n  k_F: 2\n", "bad.yaml: controller.k_F: duplicate key"},
      {"robot:\n  tip: [0, 0, 0]\n", "bad.yaml: robot.tip: unknown key for robot.kind planar (chain only)"},
      {"robot:\n  kind: serial\n", "bad.yaml: robot.kind: must be one of planar, chain, urdf, got serial"},
      {"robot:\n  kind: chain\n", "bad.yaml: robot.joints: must be given for robot.kind chain, got nothing"},
      {"robot:\n  kind: chain\n  joints:\n    - {axis: [0, 0, 2]}\n",
       "bad.yaml: robot.joints[0].axis: must be a unit vector (| |v| - 1 | <= 1e-9), got [0, 0, 2]"},
      {"robot:\n  kind: chain\n  joints:\n    - {inertia: [[1, 0, 0], [0, -1, 0], [0, 0, 1]]}\n",
       "bad.yaml: robot.joints[0].inertia: must be positive semi-definite (smallest eigenvalue -1), got [[1, 0, 0], "
       "[0, -1, 0], [0, 0, 1]]"},
      {"name: my run\n",
       "bad.yaml: name: must be a non-empty name of letters, digits, '_', '-' and '.', got my run"},
      {"tuning:\n  terminal_error: 0\n",
       "bad.yaml: tuning.terminal_error: must be > 0 (a bound) or negative (no constraint), got 0"},
      {"tuning:\n  c_req: 1.5\n",
       "bad.yaml: tuning.c_req: must be in (0, 1] (a level of E; 1 is the analytic bound of (11)) or negative (no "
       "constraint), got 1.5"},
      {"tuning:\n  free: [K_e, K_e]\n", "bad.yaml: tuning.free[1]: duplicate gain name, got K_e"},
      {"tuning:\n  lower: 5\n  upper: 2\n", "bad.yaml: tuning.upper: must be > tuning.lower (5), got 2"},
      {"- 1\n- 2\n", "bad.yaml: (document): must be a mapping of keys, got [1, 2]"},
      {"controller:\n  K_s: [1, 2\n  k_F: 3\n", "bad.yaml: line 3, column 6: end of sequence flow not found"},
      {"robot:\n  kind: planar\n   lengths: [1]\n", "bad.yaml: line 3, column 11: illegal map value"},
  };
  std::set<std::string> distinct;
  for (const auto& c : cases) {
    INFO(c.yaml);
    const std::string msg = error_of(c.yaml);
    CHECK(msg == c.message);
    CHECK(msg.find('\n') == std::string::npos);  // one line
    CHECK(msg.find(VFF_SOURCE_DIR) == std::string::npos);
    distinct.insert(msg);
  }
  CHECK(distinct.size() == cases.size());

  // a missing file is named as given
  CHECK(error_of([] { vff::load_study("no_such_scenario.yaml").model; }) == "no_such_scenario.yaml: cannot open file");
  CHECK(error_of([] { vff::load_study("models/no_such_dir/x.yaml").model; }) ==
        "models/no_such_dir/x.yaml: cannot open file");
}

TEST_CASE("scenario: pi expressions are the only non-decimal numbers", "[scenario]") {
  const Model m = load("initial:\n  xi_theta_ee: [-pi, 0.5*pi, 3 * pi / 4]\n  p_ee: ['pi/8', +0.5, -1.5e-1]\n");
  const json& e = m.echo["initial"];
  CHECK(e["xi_theta_ee"][0].get<double>() == -kPi);
  CHECK(e["xi_theta_ee"][1].get<double>() == 0.5 * kPi);
  CHECK(e["xi_theta_ee"][2].get<double>() == 3 * kPi / 4);
  CHECK(e["p_ee"][0].get<double>() == kPi / 8);
  CHECK(e["p_ee"][1].get<double>() == 0.5);
  CHECK(e["p_ee"][2].get<double>() == -0.15);
  CHECK(error_of("initial:\n  F_e: pi/0\n") == "bad.yaml: initial.F_e: must be a number (or [-][a*]pi[/b]), got pi/0");
  CHECK(error_of("initial:\n  F_e: 1/2\n") == "bad.yaml: initial.F_e: must be a number (or [-][a*]pi[/b]), got 1/2");
  CHECK(error_of("initial:\n  F_e: --pi\n") == "bad.yaml: initial.F_e: must be a number (or [-][a*]pi[/b]), got --pi");
}

TEST_CASE("scenario: missing keys take the paper's values", "[scenario]") {
  const Model fig4 = load_file("models/paper_fig4.yaml");
  const Model defaults = vff::load_study_string("name: defaults\n", "defaults.yaml").model;
  CHECK(defaults.name == "defaults");
  CHECK(physics_of(defaults.echo) == physics_of(fig4.echo));
  CHECK(defaults.ctrl.goal_grad_norm == fig4.ctrl.goal_grad_norm);
  CHECK(defaults.plant.camera.g_wc.R == fig4.plant.camera.g_wc.R);
  CHECK(defaults.init.q == fig4.init.q);

  // an empty file and a null `name:` also give the paper scenario, named after the file
  const Model empty = vff::load_study_string("", "runs/empty.yaml").model;
  CHECK(empty.name == "empty");
  CHECK(physics_of(empty.echo) == physics_of(fig4.echo));
  const Model null_name = vff::load_study_string("name:\n", "null name.yaml").model;
  CHECK(null_name.name == "null_name");
  CHECK(physics_of(null_name.echo) == physics_of(fig4.echo));

  // the model files write every key: each of the echo's key paths appears in the file
  for (const auto& rel : kModelFiles) {
    INFO(rel);
    const std::string text = read_text(rel);
    std::set<std::string> paths;
    json e = load_file(rel).echo;
    e.erase("derived");
    key_paths(e, "", paths);
    for (const auto& p : paths) {
      const auto depth = static_cast<std::size_t>(std::count(p.begin(), p.end(), '.'));
      std::string line(1, '\n');
      line.append(2 * depth, ' ').append(p.substr(p.find_last_of('.') + 1)).append(":");
      INFO(p);
      CHECK(text.find(line) != std::string::npos);
    }
  }
}

TEST_CASE("scenario: the core's loader leaves the analyses' sections to load_study", "[scenario]") {
  // The core (src/scenario) does not read certificate: or tuning:; it names the loader that does.
  CHECK(error_of([] { vff::load_scenario_string("certificate: {floor: 1e-12}\n", "core.yaml"); }) ==
        "core.yaml: certificate: a section of the analyses, read by vff::load_study (analysis/common/study.hpp)");
  CHECK(error_of([] { vff::load_scenario_string("tuning: {}\n", "core.yaml"); }).find("core.yaml: tuning: a section "
                                                                                      "of the analyses") == 0);
  const vff::Model core = vff::load_scenario_string("name: core\n", "core.yaml");
  CHECK_FALSE(core.echo.contains("certificate"));
  // load_study reads them with their own readers, into the Study and into the echo.
  const vff::Study s = vff::load_study_string("certificate: {floor: 1e-12}\n", "study.yaml");
  CHECK(s.cert.floor == 1e-12);
  CHECK(s.model.echo["certificate"]["floor"].get<double>() == 1e-12);
  CHECK_FALSE(s.tuning.present);
  CHECK_FALSE(s.model.echo.contains("tuning"));
  CHECK(s.model.echo == vff::reload_study(s.model.echo, "echo").model.echo);
  // Inside a section, the reader's messages are the loader's.
  CHECK(error_of([] { vff::load_study_string("certificate: {flor: 1}\n", "study.yaml"); }) ==
        "study.yaml: certificate.flor: unknown key");
  CHECK(error_of([] { vff::load_study_string("tuning: {t_end: -1}\n", "study.yaml"); }).find("study.yaml: tuning.t_end: "
                                                                                             "must be > 0") == 0);
}
