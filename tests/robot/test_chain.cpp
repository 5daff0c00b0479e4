// Kinematics and dynamics of src/robot/chain.hpp (MODEL.md §3).
//
// The paper's planar arm is checked against hand-derived closed forms (forward kinematics,
// the 3-link mass matrix of uniform rods). Then one generic battery runs on three chains —
// the planar arm, the planar arm with gravity in its plane, and a 7-joint spatial chain with
// mixed axes, offsets and full inertias — to show that planar and spatial arms are the same
// code: M SPD, J_pos/J_b against finite differences of the pose, ∂M/∂q against finite
// differences of M, C against a finite-difference Christoffel matrix, Ṁ − 2C skew, C q̇
// against the Lagrangian, g against the potential, and M against the kinetic energy built
// from the links' body velocities (an independent route).
#include <catch2/catch.hpp>

#include <numbers>
#include <random>
#include <string>

#include "robot/chain.hpp"
#include "support/fd.hpp"
#include "support/matchers.hpp"

using namespace vff;
using namespace vff::test;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kSamples = 20;  // random (q, q̇) per chain

const std::vector<double> kLengths{0.2, 0.2, 0.1};
const std::vector<double> kMasses{1.0, 1.0, 0.5};

Chain paper_arm() { return planar_arm(kLengths, kMasses); }

Chain paper_arm_gravity_in_plane() {
  Chain c = paper_arm();
  c.gravity = Vec3d(0, -9.81, 0);
  return c;
}

/// 7 joints (kMaxDof) with axes along x, y, z and one oblique axis, non-zero offsets, COMs
/// off the joint axes, full (non-diagonal) inertias, a non-trivial base and an oblique gravity.
Chain spatial_chain() {
  std::mt19937_64 rng(60221);
  const Vec3d axes[] = {Vec3d::UnitZ(), Vec3d::UnitY(), Vec3d::UnitX(), Vec3d::UnitY(),
                        Vec3d(1, -2, 0.5).normalized(), Vec3d::UnitX(), Vec3d::UnitZ()};
  Chain c;
  for (const Vec3d& a : axes) {
    Joint j;
    j.axis = a;
    j.offset = random_vector<3>(rng, 0.3);
    j.mass = uniform(rng, 0.5, 2.0);
    j.com = random_vector<3>(rng, 0.1);
    const Mat3d A = random_vector<9>(rng, 0.2).reshaped(3, 3);
    j.inertia = A * A.transpose() + 0.01 * Mat3d::Identity();
    c.joints.push_back(j);
  }
  c.base = random_pose(rng, 0.7, 0.2);
  c.tip = random_vector<3>(rng, 0.1);
  c.gravity = 9.81 * random_unit_vector(rng);
  return c;
}

VecNd random_q(std::mt19937_64& rng, int n, double scale = kPi) {
  VecNd q(n);
  for (int i = 0; i < n; ++i) q(i) = uniform(rng, -scale, scale);
  return q;
}

/// The chain made of joints 0..i whose "hand" is link i's centre of mass: its hand pose is
/// (c_i, R_i) and its body Jacobian gives link i's body velocity.
Chain link_com_chain(const Chain& c, int i) {
  Chain ci = c;
  ci.joints.resize(i + 1);
  ci.tip = c.joints[i].com;
  return ci;
}

/// Kinetic energy Σ ½ m_i |v_ci|² + ½ ω_iᵀ I_i ω_i from the body velocities of the links'
/// COM frames (forward_kinematics' J_b), not from mass_matrix.
double kinetic_energy(const Chain& c, const VecNd& q, const VecNd& qd) {
  double T = 0;
  for (int i = 0; i < c.dof(); ++i) {
    const Chain ci = link_com_chain(c, i);
    const Kinematics<double> k = forward_kinematics<double>(ci, VecNd(q.head(i + 1)));
    const Vec6d V = k.J_b * qd.head(i + 1);
    const Vec3d v = V.head<3>(), w = V.tail<3>();
    T += 0.5 * c.joints[i].mass * v.squaredNorm() + 0.5 * w.dot(c.joints[i].inertia * w);
  }
  return T;
}

/// Potential energy −Σ m_i g_wᵀ c_i(q).
double potential_energy(const Chain& c, const VecNd& q) {
  double U = 0;
  for (int i = 0; i < c.dof(); ++i) {
    const Vec3d ci = hand_pose<double>(link_com_chain(c, i), VecNd(q.head(i + 1))).p;
    U -= c.joints[i].mass * c.gravity.dot(ci);
  }
  return U;
}

MatNd mass(const Chain& c, const VecNd& q) { return mass_matrix<double>(c, q); }

/// ∂M/∂q_k by central differences of mass_matrix.
std::vector<MatNd> fd_dM(const Chain& c, const VecNd& q) {
  std::vector<MatNd> dM;
  for (int k = 0; k < c.dof(); ++k) {
    const auto M_along = [&](double t) {
      VecNd qt = q;
      qt(k) += t;
      return Eigen::MatrixXd(mass(c, qt));
    };
    dM.push_back(fd_derivative(M_along, 0.0, kFdRelStep * std::max(1.0, std::abs(q(k)))));
  }
  return dM;
}

/// Christoffel matrix written out from a list of ∂M/∂q_k (the test's own transcription of
/// MODEL.md §3: C_ij = Σ_k ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k).
MatNd christoffel_reference(const std::vector<MatNd>& dM, const VecNd& qd) {
  const int n = static_cast<int>(qd.size());
  MatNd C = MatNd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) C(i, j) += 0.5 * (dM[k](i, j) + dM[j](i, k) - dM[i](j, k)) * qd(k);
  return C;
}

// ---- the paper's planar arm in closed form ------------------------------------------------

/// Hand pose: p = Σ l_i (cos θ_i, sin θ_i, 0), θ_i = q_1 + … + q_i, R = Rz(θ_3).
Pose<double> planar_fk_closed_form(const VecNd& q) {
  Pose<double> g;
  double th = 0;
  for (int i = 0; i < 3; ++i) {
    th += q(i);
    g.p += kLengths[i] * Vec3d(std::cos(th), std::sin(th), 0);
  }
  g.R << std::cos(th), -std::sin(th), 0, std::sin(th), std::cos(th), 0, 0, 0, 1;
  return g;
}

/// 3-link planar mass matrix of uniform rods (COM at r_i = l_i/2, I_i = m_i l_i²/12),
/// derived by hand from T = Σ ½ m_i |ċ_i|² + ½ I_i θ̇_i².
MatNd planar_mass_closed_form(const VecNd& q) {
  const double l1 = kLengths[0], l2 = kLengths[1];
  const double r1 = kLengths[0] / 2, r2 = kLengths[1] / 2, r3 = kLengths[2] / 2;
  const double m1 = kMasses[0], m2 = kMasses[1], m3 = kMasses[2];
  const double I1 = m1 * kLengths[0] * kLengths[0] / 12, I2 = m2 * kLengths[1] * kLengths[1] / 12,
               I3 = m3 * kLengths[2] * kLengths[2] / 12;
  const double c2 = std::cos(q(1)), c3 = std::cos(q(2)), c23 = std::cos(q(1) + q(2));
  MatNd M(3, 3);
  M(2, 2) = m3 * r3 * r3 + I3;
  M(1, 2) = m3 * (r3 * r3 + l2 * r3 * c3) + I3;
  M(0, 2) = m3 * (r3 * r3 + l2 * r3 * c3 + l1 * r3 * c23) + I3;
  M(1, 1) = m2 * r2 * r2 + I2 + m3 * (l2 * l2 + r3 * r3 + 2 * l2 * r3 * c3) + I3;
  M(0, 1) = m2 * (r2 * r2 + l1 * r2 * c2) + I2 +
            m3 * (l2 * l2 + r3 * r3 + 2 * l2 * r3 * c3 + l1 * l2 * c2 + l1 * r3 * c23) + I3;
  M(0, 0) = m1 * r1 * r1 + I1 + m2 * (l1 * l1 + r2 * r2 + 2 * l1 * r2 * c2) + I2 +
            m3 * (l1 * l1 + l2 * l2 + r3 * r3 + 2 * l1 * l2 * c2 + 2 * l2 * r3 * c3 + 2 * l1 * r3 * c23) + I3;
  M(1, 0) = M(0, 1);
  M(2, 0) = M(0, 2);
  M(2, 1) = M(1, 2);
  return M;
}

}  // namespace

TEST_CASE("robot: planar arm: forward kinematics equals the closed form", "[robot][kinematics]") {
  const Chain arm = paper_arm();
  std::mt19937_64 rng(101);
  for (int s = 0; s < kSamples; ++s) {
    const VecNd q = random_q(rng, 3);
    CAPTURE(q.transpose());
    const Pose<double> g_ref = planar_fk_closed_form(q);
    REQUIRE_THAT(hand_pose<double>(arm, q), IsNearSE3(g_ref, kTight));
    const Kinematics<double> k = forward_kinematics<double>(arm, q);
    REQUIRE_THAT(k.g_wh, IsNearSE3(g_ref, kTight));
    REQUIRE_THAT(k.g_wh.R, IsNear(g_ref.R, kTight));
    // MODEL.md §3: J_b = [R_whᵀ J_pos; 0 0 0; 0 0 0; 1 1 1].
    Eigen::MatrixXd Jb_ref(6, 3);
    Jb_ref.topRows<3>() = g_ref.R.transpose() * k.J_pos;
    Jb_ref.block(3, 0, 2, 3).setZero();
    Jb_ref.row(5).setOnes();
    REQUIRE_THAT(k.J_b, IsNear(Jb_ref, kTight));
  }
}

TEST_CASE("robot: planar arm: M equals the hand-derived 3-link mass matrix", "[robot][dynamics]") {
  const Chain arm = paper_arm();
  std::mt19937_64 rng(202);
  for (int s = 0; s < kSamples; ++s) {
    const VecNd q = random_q(rng, 3);
    CAPTURE(q.transpose());
    REQUIRE_THAT(mass(arm, q), IsNear(planar_mass_closed_form(q), kTight));
    // Gravity along −z is normal to the plane of motion: g(q) = 0 (MODEL.md §3).
    Dynamics d;
    dynamics(arm, q, d);
    REQUIRE_THAT(d.g, IsNear(Eigen::VectorXd::Zero(3), kTight));
    REQUIRE_THAT(d.M, IsNear(planar_mass_closed_form(q), kTight));
  }
}

TEST_CASE("robot: paper's initial configuration: g_ho(0) from MODEL.md section 11", "[robot][kinematics][paper]") {
  const Chain arm = paper_arm();
  VecNd q0(3);
  q0 << -kPi / 2, kPi / 2, kPi / 2;
  Pose<double> g_wo;
  g_wo.p = Vec3d(0.47, 0.05, 0);
  const Pose<double> g_wh = hand_pose<double>(arm, q0);
  REQUIRE_THAT(g_wh.p, IsNear(Vec3d(0.2, -0.1, 0), kTight));
  const Pose<double> g_ho = g_wh.inverse() * g_wo;
  REQUIRE_THAT(g_ho.p, IsNear(Vec3d(0.15, -0.27, 0), kTight));
  REQUIRE_THAT(log_so3<double>(g_ho.R), IsNear(Vec3d(0, 0, -kPi / 2), kTight));
}

TEST_CASE("robot: planar and spatial chains: one battery of derivative checks", "[robot][dynamics][derivative]") {
  const std::string kind = GENERATE(as<std::string>{}, "planar", "planar gravity in plane", "spatial 7 joints");
  const Chain chain = kind == "planar" ? paper_arm() : kind == "spatial 7 joints" ? spatial_chain() : paper_arm_gravity_in_plane();
  const int n = chain.dof();
  // One random (q, q̇) per generated sample index; the seed is fixed by (kind, s).
  const int s = GENERATE(range(0, kSamples));
  std::mt19937_64 rng(kind.size() * 7919 + static_cast<std::uint64_t>(s));
  CAPTURE(kind);
  {
    const VecNd q = random_q(rng, n);
    const VecNd qd = random_q(rng, n, 2.0);
    CAPTURE(s, q.transpose(), qd.transpose());

    Dynamics d;
    dynamics(chain, q, d);
    const MatNd M = mass(chain, q);

    SECTION("M is symmetric positive definite and agrees across entry points") {
      REQUIRE_THAT(M, IsSymmetricPositiveDefinite(kTight));
      REQUIRE_THAT(d.M, IsNear(M, kTight));
    }

    SECTION("M is the Hessian of the kinetic energy built from link body velocities") {
      // T is quadratic in q̇, so M_ij = T(e_i + e_j) − T(e_i) − T(e_j) exactly.
      MatNd M_T(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const VecNd ei = VecNd::Unit(n, i), ej = VecNd::Unit(n, j);
          M_T(i, j) = kinetic_energy(chain, q, VecNd(ei + ej)) - kinetic_energy(chain, q, ei) - kinetic_energy(chain, q, ej);
        }
      REQUIRE_THAT(M, IsNear(M_T, kTight));
    }

    SECTION("J_pos and J_b equal finite differences of the hand pose") {
      const Kinematics<double> k = forward_kinematics<double>(chain, q);
      const auto p_of = [&](const VecNd& x) { return Vec3d(hand_pose<double>(chain, x).p); };
      const auto g_of = [&](const VecNd& x) { return hand_pose<double>(chain, x); };
      REQUIRE_THAT(k.J_pos, IsNear(fd_jacobian(p_of, q), kFd));
      REQUIRE_THAT(k.J_b, IsNear(fd_body_jacobian(g_of, q), kFd));
      // vee(g⁻¹ ġ) along q(t) = q + t q̇ equals J_b q̇.
      const auto g_along = [&](double t) { return hand_pose<double>(chain, VecNd(q + t * qd)); };
      REQUIRE_THAT(k.J_b * qd, IsNear(fd_body_velocity(g_along, 0.0), kFd));
    }

    SECTION("dM/dq (closed form and AD) equals finite differences of mass_matrix") {
      const std::vector<MatNd> dM_fd = fd_dM(chain, q);
      const std::vector<MatNd> dM = mass_matrix_derivatives(chain, q);
      REQUIRE(static_cast<int>(dM.size()) == n);
      // dynamics() is a hand-derived closed form; dynamics_ad() is forward-mode AD of
      // mass_matrix<>: two independent exact routes, so they agree to round-off.
      Dynamics d_ad;
      dynamics_ad(chain, q, d_ad);
      REQUIRE_THAT(d_ad.M, IsNear(M, kTight));
      REQUIRE_THAT(d_ad.g, IsNear(d.g, kTight));
      for (int k = 0; k < n; ++k) {
        CAPTURE(k);
        REQUIRE_THAT(dM[k], IsNear(dM_fd[k], kFd));
        REQUIRE_THAT(d_ad.dM[k], IsNear(dM_fd[k], kFd));
        REQUIRE_THAT(d.dM[k], IsNear(dM[k], kTight));
        REQUIRE_THAT(d.dM[k], IsNear(d_ad.dM[k], kTight));
      }
    }

    SECTION("C equals the Christoffel matrix built from finite differences; Mdot - 2C is skew") {
      const MatNd C = christoffel(d.dM, n, qd);
      REQUIRE_THAT(C, IsNear(christoffel_reference(fd_dM(chain, q), qd), kFd));
      MatNd Mdot = MatNd::Zero(n, n);
      for (int k = 0; k < n; ++k) Mdot += d.dM[k] * qd(k);
      REQUIRE_THAT(Mdot - 2 * C, IsSkew(kTight));
      // Ṁ itself against the time derivative of M along q + t q̇.
      const auto M_along = [&](double t) { return Eigen::MatrixXd(mass(chain, VecNd(q + t * qd))); };
      REQUIRE_THAT(Mdot, IsNear(fd_derivative(M_along, 0.0), kFd));
      // The skew check can fail: C'_ij = Σ_k (∂_k M_ij − ½ ∂_i M_jk) q̇_k is another valid
      // factorisation (C' q̇ = C q̇) but not the Christoffel one, and Ṁ − 2C' is not skew.
      MatNd C_alt = MatNd::Zero(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          for (int k = 0; k < n; ++k) C_alt(i, j) += (d.dM[k](i, j) - 0.5 * d.dM[i](j, k)) * qd(k);
      REQUIRE_THAT(C_alt * qd, IsNear(C * qd, kTight));
      REQUIRE(rejects(IsSkew(kDetectFactor * kFd), Eigen::MatrixXd(Mdot - 2 * C_alt)));
    }

    SECTION("C(q, qd) qd is the Coriolis vector d/dt(dT/dqd) - dT/dq of the Lagrangian") {
      // ∂T/∂q̇ of the quadratic T by a unit-step central difference (exact up to round-off).
      const auto p_of = [&](const VecNd& x, const VecNd& v) {
        VecNd p(n);
        for (int i = 0; i < n; ++i) {
          const VecNd ei = VecNd::Unit(n, i);
          p(i) = 0.5 * (kinetic_energy(chain, x, VecNd(v + ei)) - kinetic_energy(chain, x, VecNd(v - ei)));
        }
        return p;
      };
      const auto p_along = [&](double t) { return Eigen::VectorXd(p_of(VecNd(q + t * qd), qd)); };
      const Eigen::VectorXd dp_dt = fd_derivative(p_along, 0.0);
      const auto T_of_q = [&](const VecNd& x) { return kinetic_energy(chain, x, qd); };
      const Eigen::VectorXd coriolis = dp_dt - fd_gradient(T_of_q, q);
      REQUIRE_THAT(christoffel(d.dM, n, qd) * qd, IsNear(coriolis, kFd));
    }

    SECTION("gravity vector is the gradient of the potential energy") {
      const auto U_of = [&](const VecNd& x) { return potential_energy(chain, x); };
      const Eigen::VectorXd g_fd = fd_gradient(U_of, q);
      REQUIRE_THAT(d.g, IsNear(g_fd, kFd));
      VecNd g2;
      mass_matrix<double>(chain, q, &g2);
      REQUIRE_THAT(g2, IsNear(d.g, kTight));
    }
  }
}

TEST_CASE("robot: planar arm with gravity in the plane has the closed-form gravity torque", "[robot][dynamics]") {
  // U = g Σ m_i y_ci, y_ci = Σ_{j<i} l_j sin θ_j + r_i sin θ_i: ∂U/∂q_k = g Σ_i m_i Σ_{k≤j≤i} a_ij cos θ_j.
  const Chain arm = paper_arm_gravity_in_plane();
  std::mt19937_64 rng(303);
  for (int s = 0; s < kSamples; ++s) {
    const VecNd q = random_q(rng, 3);
    double th[3], acc = 0;
    for (int i = 0; i < 3; ++i) th[i] = (acc += q(i));
    Eigen::VectorXd g_ref = Eigen::VectorXd::Zero(3);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j <= i; ++j) {
        const double a = j < i ? kLengths[j] : kLengths[i] / 2;
        for (int k = 0; k <= j; ++k) g_ref(k) += 9.81 * kMasses[i] * a * std::cos(th[j]);
      }
    Dynamics d;
    dynamics(arm, q, d);
    CAPTURE(q.transpose());
    REQUIRE_THAT(d.g, IsNear(g_ref, kTight));
  }
}
