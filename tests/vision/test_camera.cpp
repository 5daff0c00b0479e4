// Camera, image Jacobian and estimator of src/vision/camera.hpp and the estimator helpers of
// src/control/controller.hpp (MODEL.md §1, §4), on the paper's camera (MODEL.md §11):
// p_wc = (0.47, 0.05, 1), R_wc = Rx(π), λ_f = 1, features (±0.03, ±0.03, 0), p_wo = (0.47, 0.05, 0).
#include <catch2/catch.hpp>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>  // after Eigen/Core: it does not include it itself
#include <Eigen/SVD>
#include <numbers>
#include <random>

#include "control/controller.hpp"
#include "support/fd.hpp"
#include "support/matchers.hpp"
#include "vision/camera.hpp"

using namespace vff;
using namespace vff::test;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kSamples = 20;
constexpr int kEstimatorTrials = 10;
constexpr int kHalvings = 5;
constexpr double kAsymptoticError = 2e-4;  // |e_e| where the halvings start

Camera paper_camera() {
  Camera cam;
  cam.g_wc.p = Vec3d(0.47, 0.05, 1);
  cam.g_wc.R = Vec3d(1, -1, -1).asDiagonal();  // Rx(π), exactly
  cam.fx = cam.fy = 1;
  return cam;
}

std::vector<Vec3d> paper_features() {
  return {Vec3d(0.03, 0.03, 0), Vec3d(-0.03, 0.03, 0), Vec3d(-0.03, -0.03, 0), Vec3d(0.03, -0.03, 0)};
}

Pose<double> paper_g_wo() {
  Pose<double> g;
  g.p = Vec3d(0.47, 0.05, 0);
  return g;
}

Pose<double> paper_g_co() { return paper_camera().g_wc.inverse() * paper_g_wo(); }

/// ḡ_co(0) = g_co g_ee(0)⁻¹ with p_ee = (0.53, −0.95, 0), ξθ_ee = (0, 0, π/4) (Fig. 6's caption).
Pose<double> paper_gbar_co0() {
  const Pose<double> g_ee0 = make_pose<double>(Vec3d(0.53, -0.95, 0), Vec3d(0, 0, kPi / 4));
  return paper_g_co() * g_ee0.inverse();
}

VecImg<double> image(const Pose<double>& g_co) {
  VecImg<double> f;
  project_features<double>(paper_camera(), paper_features(), g_co, f);
  return f;
}

ControllerParams paper_estimator_params() {
  ControllerParams P;
  P.camera = paper_camera();
  P.features = paper_features();
  return P;
}

}  // namespace

TEST_CASE("vision: paper camera: the target projects to (x, -y) at unit depth", "[vision][camera][paper]") {
  const Pose<double> g_co = paper_g_co();
  REQUIRE_THAT(g_co.p, IsNear(Vec3d(0, 0, 1), kTight));
  VecImg<double> f;
  const double zmin = project_features<double>(paper_camera(), paper_features(), g_co, f);
  REQUIRE_THAT(zmin, IsClose(1.0, kTight));
  Eigen::VectorXd f_ref(8);
  for (int i = 0; i < 4; ++i) f_ref.segment<2>(2 * i) = Eigen::Vector2d(paper_features()[i].x(), -paper_features()[i].y());
  REQUIRE_THAT(f, IsNear(f_ref, kTight));
}

TEST_CASE("vision: image_jacobian equals finite differences of f(gbar exp(hat(xi)))", "[vision][camera][derivative]") {
  const Camera cam = paper_camera();
  const std::vector<Vec3d> s = paper_features();
  std::vector<Pose<double>> estimates{paper_g_co(), paper_gbar_co0()};
  std::mt19937_64 rng(424242);
  for (int i = 0; i < kSamples; ++i) {
    // Random estimates in front of the camera: a perturbation of g_co of up to 0.3 m and 1 rad.
    Pose<double> g = paper_g_co() * random_pose(rng, uniform(rng, 0.0, 1.0), 0.3);
    estimates.push_back(g);
  }
  for (const Pose<double>& gbar : estimates) {
    CAPTURE(gbar);
    VecImg<double> f0;
    REQUIRE(project_features<double>(cam, s, gbar, f0) > cam.z_min);
    const auto f_of = [&](const Pose<double>& g) {
      VecImg<double> f;
      project_features<double>(cam, s, g, f);
      return f;
    };
    const MatImg6<double> J = image_jacobian<double>(cam, s, gbar);
    REQUIRE_THAT(J, IsNear(fd_jacobian_se3(f_of, gbar), kFd));
  }
}

TEST_CASE("vision: with pixel intrinsics the image and its Jacobian are the normalised ones scaled and shifted",
          "[vision][camera][derivative]") {
  const Camera unit = paper_camera();
  Camera px = unit;
  px.fx = 600;
  px.fy = 550;
  px.cx = 320;
  px.cy = 240;
  const std::vector<Vec3d> s = paper_features();
  std::mt19937_64 rng(31337);
  for (int i = 0; i < kSamples; ++i) {
    const Pose<double> g = paper_g_co() * random_pose(rng, uniform(rng, 0.0, 1.0), 0.3);
    VecImg<double> f1, fp;
    project_features<double>(unit, s, g, f1);
    project_features<double>(px, s, g, fp);
    const MatImg6<double> J1 = image_jacobian<double>(unit, s, g), Jp = image_jacobian<double>(px, s, g);
    for (int k = 0; k < f1.size(); k += 2) {
      CHECK(fp(k) == Approx(600 * f1(k) + 320).epsilon(1e-14));
      CHECK(fp(k + 1) == Approx(550 * f1(k + 1) + 240).epsilon(1e-14));
      for (int j = 0; j < 6; ++j) {
        CHECK(Jp(k, j) == Approx(600 * J1(k, j)).epsilon(1e-14).margin(1e-12));
        CHECK(Jp(k + 1, j) == Approx(550 * J1(k + 1, j)).epsilon(1e-14).margin(1e-12));
      }
    }
    const auto f_of = [&](const Pose<double>& gg) {
      VecImg<double> f;
      project_features<double>(px, s, gg, f);
      return f;
    };
    REQUIRE_THAT(Jp, IsNear(fd_jacobian_se3(f_of, g), 600 * kFd));
    // The image's edges: inside() is the distance to the nearest one, negative outside.
    px.width = 640;
    px.height = 480;
    CHECK(px.inside(320, 240) == 240);
    CHECK(px.inside(-1, 240) == -1);
    CHECK(px.inside(100, 479) == 1);
    px.width = px.height = 0;
  }
}

TEST_CASE("vision: paper image Jacobian: singular values (2, 2, 0.085, 0.085, 0.0018, 0.0018)", "[vision][camera][paper]") {
  const MatImg6<double> J = image_jacobian<double>(paper_camera(), paper_features(), paper_g_co());
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  const Eigen::VectorXd sv = svd.singularValues();
  const double reference[6] = {2, 2, 0.085, 0.085, 0.0018, 0.0018};
  for (int i = 0; i < 6; ++i) {
    CAPTURE(i, sv(i));
    REQUIRE_THAT(round_sig(sv(i), kTwoDigits), IsCloseRel(reference[i], kTight));
  }
}

TEST_CASE("vision: estimator: ê_e - e_e = O(|e_e|^2), halving e_e quarters the gap", "[vision][estimator][derivative]") {
  const ControllerParams P = paper_estimator_params();
  const Pose<double> g_co = paper_g_co();
  const VecImg<double> f_meas = image(g_co);
  std::mt19937_64 rng(8128);
  for (int trial = 0; trial < kEstimatorTrials; ++trial) {
    // A random direction, |ξ0| = kAsymptoticError: with cond(J) ≈ 1100 the quadratic term
    // dominates the higher ones only below |e_e| ≈ 1e-3 (at |e_e| = 0.2 the gap is ~30 % of
    // |e_e| and halving gives ratios 2.2–3), so the halvings start there.
    const Vec6d xi0 = kAsymptoticError * random_vector<6>(rng).normalized();
    CAPTURE(trial, xi0.transpose());
    double previous_gap = 0;
    for (int k = 0; k < kHalvings; ++k) {
      const double scale = std::ldexp(1.0, -k);
      const Pose<double> g_ee = exp_se3<double>(Vec6d(scale * xi0));
      const Pose<double> gbar_co = g_co * g_ee.inverse();
      Vec6<double> e_hat;
      LsqInfo info;
      estimate_error<double>(P, gbar_co, f_meas, e_hat, &info);
      REQUIRE(info.full_rank());
      const double gap = (e_hat - err<double>(g_ee)).norm();
      CAPTURE(k, scale, gap, previous_gap);
      if (k > 0) {
        const double ratio = previous_gap / gap;
        CAPTURE(ratio);
        REQUIRE(ratio >= kSecondOrderRatioLo);
        REQUIRE(ratio <= kSecondOrderRatioHi);
      }
      previous_gap = gap;
    }
  }
}

TEST_CASE("vision: estimator: an exact estimate gives ê_e = 0", "[vision][estimator]") {
  const ControllerParams P = paper_estimator_params();
  const Pose<double> g_co = paper_g_co();
  Vec6<double> e_hat;
  LsqInfo info;
  const double zmin = estimate_error<double>(P, g_co, image(g_co), e_hat, &info);
  REQUIRE_THAT(zmin, IsClose(1.0, kTight));
  REQUIRE_THAT(e_hat, IsNear(Vec6d::Zero(), kTight));
}

TEST_CASE("vision: rotation_from_eR equals exp(asin|e|/|e| hat(e)) on |e| <= 1", "[vision][estimator]") {
  std::mt19937_64 rng(1618);
  std::vector<Vec3d> es{Vec3d::Zero(), Vec3d(1e-12, 0, 0), Vec3d(0, 0, 1), Vec3d(0, -1, 0)};
  for (double r : {1e-9, 1e-4, 0.1, 0.5, 0.9, 0.999, 1.0}) es.push_back(r * random_unit_vector(rng));
  for (int i = 0; i < kSamples; ++i) es.push_back(uniform(rng, 0.0, 1.0) * random_unit_vector(rng));
  for (const Vec3d& e : es) {
    CAPTURE(e.transpose());
    double n2 = -1;
    bool clamped = true;
    const Mat3d R = rotation_from_eR<double>(e, &n2, &clamped);
    const double n = e.norm();
    const Vec3d w = n > 0 ? Vec3d(std::asin(std::min(n, 1.0)) / n * e) : Vec3d::Zero();
    REQUIRE_THAT(R, IsNear(exp_so3<double>(w), kTight));
    REQUIRE_THAT(e_R<double>(R), IsNear(e, kTight));  // (11) inverts e_R on its domain
    REQUIRE_THAT(n2, IsClose(e.squaredNorm(), kTight));
    REQUIRE_FALSE(clamped);
  }
  // Outside the domain: clamped to |e| = 1, a rotation by π/2 about e.
  const Vec3d e_out = 1.5 * random_unit_vector(rng);
  bool clamped = false;
  const Mat3d R_out = rotation_from_eR<double>(e_out, nullptr, &clamped);
  REQUIRE(clamped);
  REQUIRE_THAT(R_out, IsNear(exp_so3<double>(Vec3d(kPi / 2 * e_out.normalized())), kTight));
}

TEST_CASE("vision: rotation_from_eR is smooth at e = 0", "[vision][estimator][ad]") {
  using AD3 = Eigen::AutoDiffScalar<Eigen::Vector3d>;
  const auto jac_ad = [](const Vec3d& e0) {
    Vec3<AD3> e;
    for (int i = 0; i < 3; ++i) e(i) = AD3(e0(i), 3, i);
    const Mat3<AD3> R = rotation_from_eR<AD3>(e, nullptr, nullptr);
    Eigen::MatrixXd J(9, 3);
    for (int i = 0; i < 9; ++i) J.row(i) = R(i).derivatives().transpose();
    return J;
  };
  const auto R_flat = [](const Vec3d& e) {
    const Mat3d R = rotation_from_eR<double>(e, nullptr, nullptr);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(R.data(), 9));
  };
  // At 0 the derivative is that of exp at 0: ∂R/∂e_k = hat(e_k).
  Eigen::MatrixXd J0_expected(9, 3);
  for (int k = 0; k < 3; ++k) {
    const Mat3d H = hat<double>(Vec3d(Vec3d::Unit(k)));
    J0_expected.col(k) = Eigen::Map<const Eigen::VectorXd>(H.data(), 9);
  }
  const Eigen::MatrixXd J0 = jac_ad(Vec3d::Zero());
  REQUIRE_THAT(J0, IsNear(J0_expected, kTight));
  REQUIRE_THAT(J0, IsNear(fd_jacobian(R_flat, Vec3d(Vec3d::Zero())), kFd));
  // Near 0: R = I + hat(e) + hat(e)²/2 + O(|e|⁴) (the O(|e|⁴) term is below kTight for
  // |e| ≤ 1e-4), and the AD derivative matches FD on differences that straddle e = 0.
  std::mt19937_64 rng(271);
  for (double r : {1e-6, 1e-4}) {
    const Vec3d e = r * random_unit_vector(rng);
    const Mat3d E = hat<double>(e);
    CAPTURE(r);
    REQUIRE_THAT(rotation_from_eR<double>(e, nullptr, nullptr), IsNear(Mat3d(Mat3d::Identity() + E + 0.5 * E * E), kTight));
    REQUIRE_THAT(jac_ad(e), IsNear(fd_jacobian(R_flat, e), kFd));
  }
  for (int i = 0; i < kSamples; ++i) {
    const Vec3d e = uniform(rng, 0.0, 0.9) * random_unit_vector(rng);
    CAPTURE(e.transpose());
    REQUIRE_THAT(jac_ad(e), IsNear(fd_jacobian(R_flat, e), kFd));
  }
}
