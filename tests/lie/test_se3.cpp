// Property and derivative suite for src/lie/se3.hpp (MODEL.md §1).
//
// One generic suite runs the group laws on SO(3) and SE(3) (TEMPLATE_TEST_CASE) at random
// states and at the hard rotation angles 0, 1e-8, π − 1e-6 and exactly π (GENERATE), each
// with random axes. Then the SO(3)/SE(3)-specific facts: φ without cancellation, the
// quaternion round trip through all four Shepperd branches, log near π, the matrix
// exponential as an independent oracle, the energy identity dE/dt = ρᵀV^b, and forward-mode
// AD through the templated functions against central finite differences.
#include <catch2/catch.hpp>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>  // after Eigen/Core: it does not include it itself
#include <numbers>
#include <random>
#include <unsupported/Eigen/MatrixFunctions>

#include "lie/se3.hpp"
#include "support/fd.hpp"
#include "support/matchers.hpp"

using namespace vff;
using namespace vff::test;

namespace {

constexpr double kPi = std::numbers::pi;
/// The hard rotation angles of STYLE.md (Tests).
constexpr double kHardAngles[] = {0.0, 1e-8, kPi - 1e-6, kPi};
constexpr int kRandomStates = 50;
constexpr int kAxesPerHardAngle = 8;

using Vec3d = Vec3<double>;
using Vec6d = Vec6<double>;
using Mat3d = Mat3<double>;
using Mat4d = Eigen::Matrix4d;
using Mat6d = Mat6<double>;

// Uniform interface over the two groups for the generic suite.
struct SO3 {
  static constexpr const char* name = "SO(3)";
  static constexpr int dim = 3;
  using Element = Mat3d;
  using Tangent = Vec3d;
  using Algebra = Mat3d;
  static Element exp(const Tangent& w) { return exp_so3<double>(w); }
  static Tangent log(const Element& R) { return log_so3<double>(R); }
  static Algebra hat(const Tangent& w) { return vff::hat<double>(w); }
  static Tangent vee(const Algebra& m) { return vff::vee<double>(m); }
  static Element mul(const Element& a, const Element& b) { return a * b; }
  static Element inv(const Element& a) { return a.transpose(); }
  static Element identity() { return Mat3d::Identity(); }
  static Algebra matrix(const Element& a) { return a; }
  static Mat3d Ad(const Element& a) { return a; }
  static Vec3d rotation_vector(const Tangent& w) { return w; }
  /// Tangent with rotation angle θ about a random axis.
  static Tangent random_tangent(std::mt19937_64& rng, double theta) { return theta * random_unit_vector(rng); }
  static Eigen::Matrix<double, 6, 1> distance(const Element& a, const Element& b) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d(0) = quat_distance(quat_from_R<double>(a), quat_from_R<double>(b));
    return d;
  }
};

struct SE3 {
  static constexpr const char* name = "SE(3)";
  static constexpr int dim = 6;
  using Element = Pose<double>;
  using Tangent = Vec6d;
  using Algebra = Mat4d;
  static Element exp(const Tangent& xi) { return exp_se3<double>(xi); }
  static Tangent log(const Element& g) { return log_se3<double>(g); }
  static Algebra hat(const Tangent& xi) { return hat_se3<double>(xi); }
  static Tangent vee(const Algebra& m) { return vee_se3<double>(m); }
  static Element mul(const Element& a, const Element& b) { return a * b; }
  static Element inv(const Element& a) { return a.inverse(); }
  static Element identity() { return Pose<double>::identity(); }
  static Algebra matrix(const Element& a) { return a.matrix(); }
  static Mat6d Ad(const Element& a) { return vff::Ad<double>(a); }
  static Vec3d rotation_vector(const Tangent& xi) { return xi.tail<3>(); }
  static Tangent random_tangent(std::mt19937_64& rng, double theta) {
    Tangent xi;
    xi.head<3>() = random_vector<3>(rng, 1.0);
    xi.tail<3>() = theta * random_unit_vector(rng);
    return xi;
  }
  static Eigen::Matrix<double, 6, 1> distance(const Element& a, const Element& b) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d(0) = quat_distance(quat_from_R<double>(a.R), quat_from_R<double>(b.R));
    d(1) = (a.p - b.p).cwiseAbs().maxCoeff();
    return d;
  }
};

/// Group elements compared through the group's own matcher: rotation by quaternion with
/// q ≡ −q, translation by max-norm.
template <class G> void require_near(const typename G::Element& a, const typename G::Element& b, double tol) {
  if constexpr (std::is_same_v<G, SO3>) {
    REQUIRE_THAT(a, IsNearSO3(b, tol));
  } else {
    REQUIRE_THAT(a, IsNearSE3(b, tol));
  }
}

/// All the group laws at one tangent vector ξ (with rotation angle θ) and a second random
/// element h.
template <class G> void check_group_laws(const typename G::Tangent& xi, double theta, std::mt19937_64& rng) {
  using T = typename G::Tangent;
  const auto g = G::exp(xi);
  const auto h = G::exp(G::random_tangent(rng, uniform(rng, 0.0, kPi)));

  // exp ∘ log = id (every angle, π included).
  require_near<G>(G::exp(G::log(g)), g, kTight);

  // log ∘ exp = id for |θ| < π; at θ = π the log is ±πξ, and both must map back to g.
  const T xi_back = G::log(g);
  if (theta < kPi) {
    REQUIRE_THAT(xi_back, IsNear(xi, kTight));
  } else {
    REQUIRE_THAT(G::rotation_vector(xi_back).norm(), IsClose(kPi, kTight));
    REQUIRE_THAT(G::rotation_vector(xi_back).cwiseAbs(), IsNear(G::rotation_vector(xi).cwiseAbs(), kTight));
  }

  // hat/vee are inverse.
  REQUIRE_THAT(G::vee(G::hat(xi)), IsNear(xi, kTight));
  const typename G::Algebra X = G::hat(T(random_vector<G::dim>(rng, 2.0)));
  REQUIRE_THAT(G::hat(G::vee(X)), IsNear(X, kTight));

  // exp(ξ) as a matrix is the matrix exponential of hat(ξ) (independent oracle).
  const typename G::Algebra Xi = G::hat(xi);
  REQUIRE_THAT(G::matrix(g), IsNear(typename G::Algebra(Xi.exp()), kTight));

  // Composition with inverse.
  require_near<G>(G::mul(g, G::inv(g)), G::identity(), kTight);
  require_near<G>(G::mul(G::inv(g), g), G::identity(), kTight);
  require_near<G>(G::inv(G::mul(g, h)), G::mul(G::inv(h), G::inv(g)), kTight);
  REQUIRE_THAT(G::matrix(G::inv(g)), IsNear(G::matrix(g).inverse(), kTight));
  REQUIRE_THAT(G::matrix(G::mul(g, h)), IsNear(G::matrix(g) * G::matrix(h), kTight));

  // Ad_{gh} = Ad_g Ad_h, Ad_{g⁻¹} = Ad_g⁻¹.
  REQUIRE_THAT(G::Ad(G::mul(g, h)), IsNear(G::Ad(g) * G::Ad(h), kTight));
  REQUIRE_THAT(G::Ad(G::inv(g)), IsNear(G::Ad(g).inverse(), kTight));

  // Ad_g ξ = vee(g hat(ξ) g⁻¹), for a random ξ.
  const T eta = random_vector<G::dim>(rng, 1.0);
  const typename G::Algebra conj = G::matrix(g) * G::hat(eta) * G::matrix(G::inv(g));
  REQUIRE_THAT(G::Ad(g) * eta, IsNear(G::vee(conj), kTight));
  // …and the conjugate is in the algebra (vee loses nothing).
  REQUIRE_THAT(G::hat(G::vee(conj)), IsNear(conj, kTight));
}

}  // namespace

TEMPLATE_TEST_CASE("lie: group laws at random states", "[lie][se3][property]", SO3, SE3) {
  std::mt19937_64 rng(20240611);
  for (int i = 0; i < kRandomStates; ++i) {
    const double theta = uniform(rng, 0.0, kPi);
    const typename TestType::Tangent xi = TestType::random_tangent(rng, theta);
    CAPTURE(TestType::name, i, theta);
    check_group_laws<TestType>(xi, theta, rng);
  }
}

TEMPLATE_TEST_CASE("lie: group laws at the hard angles 0, 1e-8, pi-1e-6, pi", "[lie][se3][property]", SO3, SE3) {
  const double theta = GENERATE(values({kHardAngles[0], kHardAngles[1], kHardAngles[2], kHardAngles[3]}));
  std::mt19937_64 rng(7 + static_cast<std::uint64_t>(theta * 1e6));
  for (int i = 0; i < kAxesPerHardAngle; ++i) {
    const typename TestType::Tangent xi = TestType::random_tangent(rng, theta);
    CAPTURE(TestType::name, theta, i, xi.transpose());
    check_group_laws<TestType>(xi, theta, rng);
  }
  // The coordinate axes, where the quaternion's largest component changes branch.
  for (int a = 0; a < 3; ++a) {
    typename TestType::Tangent xi = TestType::Tangent::Zero();
    xi(TestType::dim - 3 + a) = theta;
    CAPTURE(TestType::name, theta, a);
    check_group_laws<TestType>(xi, theta, rng);
  }
}

TEST_CASE("lie: the matchers accept q == -q and reject a different pose", "[lie][se3][matchers]") {
  std::mt19937_64 rng(11);
  for (int i = 0; i < kAxesPerHardAngle; ++i) {
    // Rotations by +π and −π about one axis are the same rotation, but sin(±π) = ±1.2e-16
    // leaves opposite-signed skew parts, so quat_from_R returns q and (almost exactly) −q.
    const Vec3d axis = random_unit_vector(rng);
    Pose<double> g_plus, g_minus;
    g_plus.p = g_minus.p = random_vector<3>(rng);
    g_plus.R = exp_so3<double>(Vec3d(kPi * axis));
    g_minus.R = exp_so3<double>(Vec3d(-kPi * axis));
    const Vec4<double> q_plus = quat_from_R<double>(g_plus.R), q_minus = quat_from_R<double>(g_minus.R);
    CAPTURE(axis.transpose(), q_plus.transpose(), q_minus.transpose());
    REQUIRE(rejects(IsNear(q_plus, kTight), Eigen::MatrixXd(q_minus)));  // a plain comparison fails…
    REQUIRE_THAT(g_minus, IsNearSE3(g_plus, kTight));                      // …the q ≡ −q one does not
    REQUIRE_THAT(g_minus.R, IsNearSO3(g_plus.R, kTight));
    // And a genuinely different pose is rejected.
    Pose<double> g_turned = g_plus;
    g_turned.R = g_plus.R * exp_so3<double>(Vec3d(1e-9 * random_unit_vector(rng)));
    REQUIRE(rejects(IsNearSE3(g_plus, kTight), g_turned));
    REQUIRE(rejects(IsNearSO3(g_plus.R, kTight), g_turned.R));
    Pose<double> g_moved = g_plus;
    g_moved.p.x() += 1e-9;
    REQUIRE(rejects(IsNearSE3(g_plus, kTight), g_moved));
  }
}

TEST_CASE("lie: hat is the cross product and e_R = sin(theta) xi", "[lie][so3]") {
  std::mt19937_64 rng(3);
  for (int i = 0; i < kRandomStates; ++i) {
    const Vec3d a = random_vector<3>(rng), b = random_vector<3>(rng);
    REQUIRE_THAT(hat<double>(a) * b, IsNear(a.cross(b), kTight));
    REQUIRE_THAT(hat<double>(a).transpose(), IsNear(-hat<double>(a), kTight));
    const double theta = uniform(rng, 0.0, kPi);
    const Vec3d axis = random_unit_vector(rng);
    const Mat3d R = exp_so3<double>(Vec3d(theta * axis));
    REQUIRE_THAT(e_R<double>(R), IsNear(std::sin(theta) * axis, kTight));
    const Pose<double> g{b, R};
    Vec6d e_expected;
    e_expected << b, std::sin(theta) * axis;
    REQUIRE_THAT(err<double>(g), IsNear(e_expected, kTight));
    REQUIRE_THAT(energy<double>(g), IsClose(0.5 * b.squaredNorm() + 1 - std::cos(theta), kTight));
  }
}

TEST_CASE("lie: phi(R) = 1 - cos(theta) to a few ulps, also at theta = 1e-8", "[lie][so3][precision]") {
  std::mt19937_64 rng(1234);
  auto check = [&](double theta) {
    for (int i = 0; i < kAxesPerHardAngle; ++i) {
      const Vec3d w = theta * random_unit_vector(rng);
      const double t = w.norm();  // the angle actually represented
      const double s = std::sin(t / 2);
      const double reference = 2 * s * s;
      CAPTURE(theta, t);
      const Mat3d R = exp_so3<double>(w);
      REQUIRE_THAT(phi<double>(R), IsCloseRel(reference, kUlps));
      // The quaternion route of MODEL.md §1, 2 |q_v|², agrees too.
      const Vec4<double> q = quat_from_R<double>(R);
      REQUIRE_THAT(2 * q.tail<3>().squaredNorm(), IsCloseRel(reference, kUlps));
    }
  };
  for (double theta : {1e-12, 1e-8, 1e-5, 1e-3, 0.1, 1.0, 2.0, 3.0, kPi - 1e-6}) check(theta);
  // The naive ½ tr(I − R) would have lost every digit at 1e-8: make sure the test could see it.
  const Vec3d w = 1e-8 * random_unit_vector(rng);
  const Mat3d R = exp_so3<double>(w);
  const double naive = 0.5 * (3.0 - R.trace());
  const double s = std::sin(w.norm() / 2);
  REQUIRE(rejects(IsCloseRel(2 * s * s, kUlps), naive));
  REQUIRE_THAT(phi<double>(Mat3d::Identity()), IsSmall(kUlps));
}

TEST_CASE("lie: quaternion round trip through all four Shepperd branches", "[lie][so3][quaternion]") {
  std::mt19937_64 rng(99);
  std::vector<Vec3d> rotvecs;
  for (double theta : kHardAngles)
    for (int a = 0; a < 3; ++a) {
      rotvecs.push_back(theta * Vec3d::Unit(a));                                               // trace or x/y/z branch
      rotvecs.push_back(theta * (Vec3d::Unit(a) + 0.1 * random_unit_vector(rng)).normalized());  // nearby
    }
  for (int i = 0; i < kRandomStates; ++i) rotvecs.push_back(uniform(rng, 0.0, kPi) * random_unit_vector(rng));
  for (const Vec3d& w : rotvecs) {
    CAPTURE(w.transpose());
    const Mat3d R = exp_so3<double>(w);
    const Vec4<double> q = quat_from_R<double>(R);
    REQUIRE_THAT(q.norm(), IsClose(1.0, kTight));
    REQUIRE(q(0) >= 0.0);
    REQUIRE_THAT(R_from_quat<double>(q), IsNear(R, kTight));
    // The closed form (cos θ/2, sin θ/2 · ξ), up to sign.
    const double t = w.norm();
    Vec4<double> q_expected;
    q_expected << std::cos(t / 2), (t > 0 ? std::sin(t / 2) / t : 0.5) * w;
    REQUIRE_THAT(quat_distance(q, q_expected), IsSmall(kTight));
    // And from a quaternion: R_from_quat normalises, quat_from_R recovers q up to sign.
    const Vec4<double> q_raw = 2.5 * q_expected;
    REQUIRE_THAT(quat_distance(quat_from_R<double>(R_from_quat<double>(q_raw)), q_expected), IsSmall(kTight));
  }
}

TEST_CASE("lie: log_so3 keeps full precision near pi", "[lie][so3][precision]") {
  std::mt19937_64 rng(2718);
  for (double delta : {1e-4, 1e-6, 1e-9, 1e-12, 0.0}) {
    for (int i = 0; i < kAxesPerHardAngle; ++i) {
      const Vec3d axis = random_unit_vector(rng);
      const double theta = kPi - delta;
      const Mat3d R = exp_so3<double>(Vec3d(theta * axis));
      const Vec3d w = log_so3<double>(R);
      CAPTURE(delta, axis.transpose(), w.transpose());
      // An acos of the trace would lose half the digits here (error ~ sqrt(eps) ~ 1e-8).
      REQUIRE_THAT(w.norm(), IsClose(theta, kTight));
      if (delta > 0) {
        REQUIRE_THAT(w, IsNear(theta * axis, kTight));
      } else {
        REQUIRE_THAT(std::abs(w.normalized().dot(axis)), IsClose(1.0, kTight));
      }
      REQUIRE_THAT(exp_so3<double>(w), IsNearSO3(R, kTight));
    }
  }
}

TEST_CASE("lie: exp/log branch thresholds are seamless", "[lie][se3][precision]") {
  // exp_so3 switches to its series at θ = 1e-4, exp_se3/log_se3 at θ = 1e-3, log_so3 at
  // |q_v| = 1e-8 (θ = 2e-8): just below and above each, the matrix exponential agrees.
  std::mt19937_64 rng(5);
  for (double theta : {0.99e-4, 1.01e-4, 0.99e-3, 1.01e-3, 1.9e-8, 2.1e-8}) {
    const Vec6d xi = SE3::random_tangent(rng, theta);
    CAPTURE(theta);
    const Pose<double> g = exp_se3<double>(xi);
    REQUIRE_THAT(g.matrix(), IsNear(Mat4d(hat_se3<double>(xi).exp()), kTight));
    REQUIRE_THAT(exp_so3<double>(Vec3d(xi.tail<3>())), IsNear(Mat3d(hat<double>(Vec3d(xi.tail<3>())).exp()), kTight));
    REQUIRE_THAT(log_se3<double>(g), IsNear(xi, kTight));
    REQUIRE_THAT(log_so3<double>(g.R), IsNearRel(Vec3d(xi.tail<3>()), kTight));
  }
}

TEST_CASE("lie: Ad_apply and Ad_transpose_apply equal the 6x6 Ad", "[lie][se3]") {
  std::mt19937_64 rng(77);
  for (int i = 0; i < kRandomStates; ++i) {
    const Pose<double> g = random_pose(rng);
    const Vec6d xi = random_vector<6>(rng), y = random_vector<6>(rng);
    REQUIRE_THAT(Ad_apply<double>(g, xi), IsNear(Ad<double>(g) * xi, kTight));
    REQUIRE_THAT(Ad_transpose_apply<double>(g, y), IsNear(Ad<double>(g).transpose() * y, kTight));
    // Duality: ⟨Ad_gᵀ y, ξ⟩ = ⟨y, Ad_g ξ⟩.
    REQUIRE_THAT(Ad_transpose_apply<double>(g, y).dot(xi), IsClose(y.dot(Ad_apply<double>(g, xi)), kTight));
  }
}

TEST_CASE("lie: dE/dt = p^T R v + e_R^T w along g exp(t hat(V))", "[lie][se3][derivative]") {
  std::mt19937_64 rng(31415);
  std::vector<Pose<double>> poses;
  for (double theta : kHardAngles) poses.push_back(random_pose(rng, theta));
  for (int i = 0; i < kRandomStates; ++i) poses.push_back(random_pose(rng));
  for (const Pose<double>& g : poses) {
    const Vec6d V = random_vector<6>(rng);
    const auto E_along = [&](double t) { return energy<double>(g * exp_se3<double>(Vec6d(t * V))); };
    const double dE_fd = fd_derivative_scalar(E_along, 0.0);
    const double dE = dE_dVb<double>(g).dot(V);
    CAPTURE(g, V.transpose());
    REQUIRE_THAT(dE, IsClose(dE_fd, kFd));
    // ρ written out as in MODEL.md §1: pᵀ R v + e_Rᵀ ω.
    REQUIRE_THAT(dE, IsClose(g.p.dot(g.R * V.head<3>()) + e_R<double>(g.R).dot(V.tail<3>()), kTight));

    // V^b = −Ad_{g⁻¹} u gives dE/dt = −e(g)ᵀ u.
    const Vec6d u = random_vector<6>(rng);
    const Vec6d Vu = -Ad_apply<double>(g.inverse(), u);
    const auto E_along_u = [&](double t) { return energy<double>(g * exp_se3<double>(Vec6d(t * Vu))); };
    REQUIRE_THAT(fd_derivative_scalar(E_along_u, 0.0), IsClose(-err<double>(g).dot(u), kFd));
    REQUIRE_THAT(dE_dVb<double>(g).dot(Vu), IsClose(-err<double>(g).dot(u), kTight));
  }
}

TEST_CASE("lie: quat_rate_body is the derivative of the quaternion of R exp(t hat(w))", "[lie][so3][derivative]") {
  std::mt19937_64 rng(8);
  for (int i = 0; i < kRandomStates; ++i) {
    const Mat3d R = random_rotation(rng, uniform(rng, 0.0, 3.0));  // away from π: quat_from_R's sign is smooth
    const Vec3d w = random_vector<3>(rng);
    const Vec4<double> q = quat_from_R<double>(R);
    const auto q_along = [&](double t) { return quat_from_R<double>(Mat3d(R * exp_so3<double>(Vec3d(t * w)))); };
    REQUIRE_THAT(quat_rate_body<double>(q, w), IsNear(fd_derivative(q_along, 0.0), kFd));
  }
}

// ---- forward-mode AD through the templated functions ------------------------------------

namespace {

using AD3 = Eigen::AutoDiffScalar<Eigen::Vector3d>;
using AD6 = Eigen::AutoDiffScalar<Vec6d>;

template <class AD, int N> Eigen::Matrix<AD, N, 1> seed(const Eigen::Matrix<double, N, 1>& x) {
  Eigen::Matrix<AD, N, 1> a;
  for (int i = 0; i < N; ++i) a(i) = AD(x(i), N, i);
  return a;
}

/// Rows: the entries of an AD matrix (column-major); cols: the seed directions.
template <class M> Eigen::MatrixXd ad_jacobian(const M& m, int n) {
  Eigen::MatrixXd J(m.size(), n);
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const auto& d = m(i).derivatives();
    for (int k = 0; k < n; ++k) J(i, k) = d.size() ? d(k) : 0.0;
  }
  return J;
}

template <class M> Eigen::MatrixXd ad_values(const M& m) {
  Eigen::MatrixXd v(m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) v(i, j) = m(i, j).value();
  return v;
}

Eigen::VectorXd flat(const Eigen::MatrixXd& m) { return Eigen::Map<const Eigen::VectorXd>(m.data(), m.size()); }

}  // namespace

TEST_CASE("lie: AD through exp_so3, log_so3 and phi equals finite differences", "[lie][so3][ad]") {
  std::mt19937_64 rng(4242);
  std::vector<Vec3d> points;
  for (double theta : {0.0, 1e-8, 1e-5, 0.3, 1.0, 2.0, 3.0}) points.push_back(theta * random_unit_vector(rng));
  for (int i = 0; i < 10; ++i) points.push_back(uniform(rng, 0.0, 3.0) * random_unit_vector(rng));
  for (const Vec3d& w0 : points) {
    CAPTURE(w0.transpose());
    // exp_so3: w ↦ R (9 × 3).
    const Mat3<AD3> R_ad = exp_so3<AD3>(seed<AD3, 3>(w0));
    REQUIRE_THAT(ad_values(R_ad), IsNear(exp_so3<double>(w0), kTight));
    const auto exp_flat = [](const Vec3d& w) { return flat(exp_so3<double>(w)); };
    REQUIRE_THAT(ad_jacobian(R_ad, 3), IsNear(fd_jacobian(exp_flat, w0), kFd));

    // log_so3 ∘ exp_so3 = id, so its AD Jacobian is exactly I (θ < π).
    const Vec3<AD3> w_back = log_so3<AD3>(R_ad);
    REQUIRE_THAT(ad_jacobian(w_back, 3), IsNear(Mat3d::Identity(), kConditioned));

    // log_so3 at R0 = exp(w0) along body perturbations: d/dδ log(R0 exp(δ)) = J_r⁻¹(w0).
    const Mat3d R0 = exp_so3<double>(w0);
    const Mat3<AD3> R_pert = R0.cast<AD3>() * exp_so3<AD3>(seed<AD3, 3>(Vec3d::Zero()));
    const Vec3<AD3> log_pert = log_so3<AD3>(R_pert);
    const auto log_of = [](const Mat3d& R) { return log_so3<double>(R); };
    REQUIRE_THAT(ad_jacobian(log_pert, 3), IsNear(fd_jacobian_so3(log_of, R0), kFd));

    // φ(exp(w)): gradient sin θ · w/θ.
    const AD3 phi_ad = phi<AD3>(R_ad);
    const auto phi_of = [](const Vec3d& w) { return phi<double>(exp_so3<double>(w)); };
    const Eigen::VectorXd g_ad = phi_ad.derivatives();
    const double t = w0.norm();
    const Vec3d g_exact = t > 0 ? Vec3d(std::sin(t) / t * w0) : Vec3d::Zero();
    REQUIRE_THAT(g_ad, IsNear(g_exact, kTight));
    REQUIRE_THAT(g_ad, IsNear(fd_gradient(phi_of, w0), kFd));
  }
}

TEST_CASE("lie: AD through exp_se3, log_se3 and energy equals finite differences", "[lie][se3][ad]") {
  std::mt19937_64 rng(5151);
  std::vector<Vec6d> points;
  for (double theta : {0.0, 1e-8, 1e-4, 0.5, 2.0, 3.0}) points.push_back(SE3::random_tangent(rng, theta));
  for (int i = 0; i < 10; ++i) points.push_back(SE3::random_tangent(rng, uniform(rng, 0.0, 3.0)));
  for (const Vec6d& xi0 : points) {
    CAPTURE(xi0.transpose());
    const Pose<AD6> g_ad = exp_se3<AD6>(seed<AD6, 6>(xi0));
    const auto exp_flat = [](const Vec6d& xi) { return flat(exp_se3<double>(xi).matrix()); };
    REQUIRE_THAT(ad_jacobian(g_ad.matrix(), 6), IsNear(fd_jacobian(exp_flat, xi0), kFd));
    REQUIRE_THAT(ad_jacobian(log_se3<AD6>(g_ad), 6), IsNear(Mat6d::Identity(), kConditioned));

    const Pose<double> g0 = exp_se3<double>(xi0);
    const Pose<AD6> g_pert = g0.cast<AD6>() * exp_se3<AD6>(seed<AD6, 6>(Vec6d::Zero()));
    const auto log_of = [](const Pose<double>& g) { return log_se3<double>(g); };
    REQUIRE_THAT(ad_jacobian(log_se3<AD6>(g_pert), 6), IsNear(fd_jacobian_se3(log_of, g0), kFd));

    // d E(g exp(ξ))/dξ at 0 is ρ(g) = dE_dVb (the energy identity, by AD this time).
    const AD6 E_ad = energy<AD6>(g_pert);
    REQUIRE_THAT(Eigen::VectorXd(E_ad.derivatives()), IsNear(dE_dVb<double>(g0), kTight));
  }
}
