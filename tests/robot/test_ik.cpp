// Inverse kinematics of the hand pose (src/robot/ik.hpp, MODEL.md §3): Levenberg–Marquardt
// on the body-frame residual, the start selecting the branch.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "robot/ik.hpp"

using namespace vff;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kResidualTol = 1e-10;  // what the scenario loader accepts

Chain paper_arm() { return planar_arm({0.2, 0.2, 0.1}, {1.0, 1.0, 0.5}); }

VecNd vec(std::initializer_list<double> v) {
  VecNd out(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) out(i++) = x;
  return out;
}

}  // namespace

TEST_CASE("ik: a reachable pose is found again from a nearby start", "[robot][ik]") {
  const Chain arm = paper_arm();
  const VecNd q_true = vec({-0.9, 1.2, 0.7});
  const Pose<double> g = hand_pose<double>(arm, q_true);
  const IkResult r = goal_configuration(arm, g, vec({-0.7, 1.0, 0.9}));
  CHECK(r.residual <= kResidualTol);
  CHECK((r.q - q_true).norm() < 1e-9);
  // the residual is the one of the returned q
  CHECK(log_se3<double>(hand_pose<double>(arm, r.q).inverse() * g).norm() == Approx(r.residual).margin(1e-15));
}

TEST_CASE("ik: the start selects the elbow branch", "[robot][ik]") {
  const Chain arm = paper_arm();
  const VecNd q_up = vec({-0.9, 1.2, 0.7});
  const Pose<double> g = hand_pose<double>(arm, q_up);
  const IkResult down = goal_configuration(arm, g, vec({0.3, -1.2, 2.0}));
  REQUIRE(down.residual <= kResidualTol);
  CHECK(down.q(1) < 0);  // the other elbow: the same hand pose
  CHECK((hand_pose<double>(arm, down.q).p - g.p).norm() < 1e-10);
}

TEST_CASE("ik: the paper's goal from the paper's start (MODEL.md §11)", "[robot][ik][paper]") {
  // g_wh_goal = g_wo g_d⁻¹: the target at (0.47, 0.05, 0), g_d = (0.03, 0, 0) without rotation
  const Chain arm = paper_arm();
  Pose<double> g;
  g.p = Vec3d(0.44, 0.05, 0);
  const IkResult r = goal_configuration(arm, g, vec({-kPi / 2, kPi / 2, kPi / 2}));
  CHECK(r.residual <= kResidualTol);
  CHECK(hand_pose<double>(arm, r.q).p.isApprox(g.p, 1e-12));
  CHECK(std::cos(r.q.sum()) == Approx(1).margin(1e-12));  // the hand's angle θ_z = q1 + q2 + q3 = 0
}

TEST_CASE("ik: an unreachable pose returns the best iterate and its residual", "[robot][ik]") {
  const Chain arm = paper_arm();
  Pose<double> g;
  g.p = Vec3d(0.8, 0, 0);  // beyond the reach 0.5 m
  const IkResult r = goal_configuration(arm, g, vec({0.1, 0.1, 0.1}));
  CHECK(r.residual > 0.1);  // far from the goal (the arm reaches 0.5 m)
  CHECK(r.residual < log_se3<double>(hand_pose<double>(arm, vec({0.1, 0.1, 0.1})).inverse() * g).norm());
}
