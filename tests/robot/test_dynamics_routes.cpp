// ∂M/∂q by two independent exact routes: the closed form of dynamics() and forward-mode AD
// of mass_matrix<> (dynamics_ad), on the planar arm and on a spatial 6-joint chain; and the
// closed form on an AutoDiffScalar against the nested route (dynamics_generic).
#include <catch2/catch.hpp>

#include <algorithm>
#include <random>

#include "robot/chain.hpp"
#include "robot/dynamics.hpp"

using namespace vff;

namespace {
constexpr double kRoutes = 1e-12;  ///< relative agreement of the two exact routes

Chain spatial_chain(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Chain c;
  for (int i = 0; i < 6; ++i) {
    Joint j;
    j.axis = Vec3d(u(rng), u(rng), u(rng)).normalized();
    j.offset = 0.2 * Vec3d(u(rng), u(rng), u(rng));
    j.mass = 1.0 + i;
    j.com = 0.1 * Vec3d(u(rng), u(rng), u(rng));
    Mat3d A;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) A(r, k) = u(rng);
    j.inertia = 0.01 * (A * A.transpose() + Mat3d::Identity());
    c.joints.push_back(j);
  }
  c.tip = Vec3d(0.1, 0, 0);
  c.gravity = Vec3d(0, -9.81, 0);
  return c;
}
}  // namespace

TEST_CASE("closed-form ∂M/∂q, M and g equal the AD route", "[robot][dynamics]") {
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> u(-3, 3);
  const Chain planar = planar_arm({0.2, 0.2, 0.1}, {1.0, 1.0, 0.5});
  const Chain spatial = spatial_chain(rng);
  for (const Chain* c : {&planar, &spatial}) {
    for (int trial = 0; trial < 5; ++trial) {
      VecNd q(c->dof());
      for (int i = 0; i < c->dof(); ++i) q(i) = u(rng);
      Dynamics a, b;
      dynamics(*c, q, a);
      dynamics_ad(*c, q, b);
      CHECK((a.M - b.M).norm() <= kRoutes * b.M.norm());
      CHECK((a.g - b.g).norm() <= kRoutes * std::max(1.0, b.g.norm()));
      double scale = 0, diff = 0;
      for (int k = 0; k < c->dof(); ++k) {
        scale = std::max(scale, b.dM[k].norm());
        diff = std::max(diff, (a.dM[k] - b.dM[k]).norm());
      }
      CHECK(scale > 0);
      CHECK(diff <= kRoutes * scale);
    }
  }
}

TEST_CASE("closed-form dynamics on an AutoDiffScalar equal the nested-AD route, values and derivatives",
          "[robot][dynamics][derivative]") {
  // What the gain sensitivities of loop (B) run (robot/dynamics.hpp on their scalar): q
  // carries two derivative directions, and every entry of M, g and ∂M/∂q_k must agree with
  // dynamics_generic (one forward pass of mass_matrix<> per joint, nested over the scalar)
  // in value and in both directions.
  using AD = Eigen::AutoDiffScalar<Eigen::Vector2d>;
  std::mt19937_64 rng(20261220);
  std::uniform_real_distribution<double> u(-3, 3);
  const Chain planar = planar_arm({0.2, 0.2, 0.1}, {1.0, 1.0, 0.5});
  const Chain spatial = spatial_chain(rng);
  for (const Chain* c : {&planar, &spatial}) {
    const int n = c->dof();
    for (int trial = 0; trial < 3; ++trial) {
      VecN<AD> q(n);
      for (int i = 0; i < n; ++i) q(i) = AD(u(rng), Eigen::Vector2d(u(rng), u(rng)));
      DynamicsT<AD> a, b;
      dynamics_closed_form<AD>(*c, q, a);
      dynamics_generic<AD>(*c, q, b);
      double scale = 0, diff = 0;
      auto compare = [&](const AD& x, const AD& y) {
        scale = std::max({scale, std::abs(y.value()), y.derivatives().cwiseAbs().maxCoeff()});
        diff = std::max({diff, std::abs(x.value() - y.value()), (x.derivatives() - y.derivatives()).cwiseAbs().maxCoeff()});
      };
      for (int i = 0; i < n; ++i) {
        compare(a.g(i), b.g(i));
        for (int j = 0; j < n; ++j) {
          compare(a.M(i, j), b.M(i, j));
          for (int k = 0; k < n; ++k) compare(a.dM[k](i, j), b.dM[k](i, j));
        }
      }
      CHECK(scale > 0);
      CHECK(diff <= kRoutes * scale);
    }
  }
}
