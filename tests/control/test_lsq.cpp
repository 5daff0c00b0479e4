// Least squares of src/linalg/lsq.hpp: values against an SVD pseudo-inverse, the AD
// overload's derivative dx = A†(db − dA x) + (AᵀA)⁻¹ dAᵀ r against finite differences of the
// double solve (with a residual large enough that the (AᵀA)⁻¹ dAᵀ r term is visible), and the
// rank report (MODEL.md §1: rank drop reported, the paper's image Jacobian not truncated).
#include <catch2/catch.hpp>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>  // after Eigen/Core: it does not include it itself
#include <Eigen/LU>
#include <Eigen/SVD>
#include <random>

#include "linalg/lsq.hpp"
#include "vision/camera.hpp"
#include "support/fd.hpp"
#include "support/matchers.hpp"

using namespace vff;
using namespace vff::test;

namespace {

using ADX = Eigen::AutoDiffScalar<Eigen::VectorXd>;
constexpr int kDirections = 2;  // derivatives along t and s at once
constexpr int kTrials = 10;

/// A(t, s) = A0 + t A1 + s A2 and b(t, s) = b0 + t b1 + s b2, all entries random.
struct Family {
  Eigen::MatrixXd A[3];
  Eigen::VectorXd b[3];
  LsqMat<double> A_at(double t, double s) const { return A[0] + t * A[1] + s * A[2]; }
  LsqVecR<double> b_at(double t, double s) const { return b[0] + t * b[1] + s * b[2]; }
};

Family random_family(std::mt19937_64& rng, int m, int k) {
  Family f;
  for (int i = 0; i < 3; ++i) {
    f.A[i] = random_vector<Eigen::Dynamic>(rng, 1.0, m * k).reshaped(m, k);
    f.b[i] = random_vector<Eigen::Dynamic>(rng, 1.0, m);
  }
  return f;
}

/// A and b as AD values at (t0, s0), seeded with d/dt (index 0) and d/ds (index 1).
void seed_family(const Family& f, double t0, double s0, LsqMat<ADX>& A, LsqVecR<ADX>& b) {
  const LsqMat<double> A0 = f.A_at(t0, s0);
  const LsqVecR<double> b0 = f.b_at(t0, s0);
  A.resize(A0.rows(), A0.cols());
  b.resize(b0.size());
  for (Eigen::Index i = 0; i < A0.rows(); ++i) {
    b(i) = ADX(b0(i), Eigen::Vector2d(f.b[1](i), f.b[2](i)));
    for (Eigen::Index j = 0; j < A0.cols(); ++j) A(i, j) = ADX(A0(i, j), Eigen::Vector2d(f.A[1](i, j), f.A[2](i, j)));
  }
}

Eigen::VectorXd pinv_solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeThinU | Eigen::ComputeThinV).solve(b);
}

/// The AD solve of the family at (t0, s0) (value and d/dt, d/ds) and central differences of
/// the double solve along t and s.
struct AdAndFd {
  LsqInfo info;
  Eigen::VectorXd x_val;
  Eigen::MatrixXd dx_ad, dx_fd;
};
AdAndFd ad_and_fd(const Family& f, double t0, double s0) {
  LsqMat<ADX> A;
  LsqVecR<ADX> b;
  seed_family(f, t0, s0, A, b);
  AdAndFd r;
  const LsqVecC<ADX> x = lsq_solve(A, b, &r.info);
  const auto k = x.size();
  r.x_val.resize(k);
  r.dx_ad.resize(k, kDirections);
  for (Eigen::Index j = 0; j < k; ++j) {
    r.x_val(j) = x(j).value();
    REQUIRE(x(j).derivatives().size() == kDirections);
    r.dx_ad.row(j) = x(j).derivatives().transpose();
  }
  const auto x_of_t = [&](double t) { return Eigen::VectorXd(lsq_solve(f.A_at(t, s0), f.b_at(t, s0))); };
  const auto x_of_s = [&](double s) { return Eigen::VectorXd(lsq_solve(f.A_at(t0, s), f.b_at(t0, s))); };
  r.dx_fd.resize(k, kDirections);
  r.dx_fd.col(0) = fd_derivative(x_of_t, t0);
  r.dx_fd.col(1) = fd_derivative(x_of_s, s0);
  return r;
}

}  // namespace

TEST_CASE("control: lsq_solve (double) equals the SVD pseudo-inverse solution", "[control][lsq]") {
  std::mt19937_64 rng(555);
  for (auto [m, k] : {std::pair{8, 6}, std::pair{6, 3}, std::pair{6, 6}, std::pair{32, 7}}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const Family f = random_family(rng, m, k);
      LsqInfo info;
      const LsqVecC<double> x = lsq_solve(f.A_at(0, 0), f.b_at(0, 0), &info);
      CAPTURE(m, k, trial);
      REQUIRE(info.full_rank());
      REQUIRE(info.cols == k);
      REQUIRE_THAT(x, IsNear(pinv_solve(f.A[0], f.b[0]), kConditioned));
      // Normal equations: Aᵀ(b − A x) = 0.
      REQUIRE_THAT(f.A[0].transpose() * (f.b[0] - f.A[0] * x), IsNear(Eigen::VectorXd::Zero(k), kConditioned));
    }
  }
}

TEST_CASE("control: lsq_solve (AD) gives the derivative of the double solve, residual term included", "[control][lsq][ad]") {
  std::mt19937_64 rng(777);
  for (auto [m, k] : {std::pair{8, 6}, std::pair{6, 3}}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const Family f = random_family(rng, m, k);
      const double t0 = uniform(rng, -0.1, 0.1), s0 = uniform(rng, -0.1, 0.1);
      CAPTURE(m, k, trial, t0, s0);
      const auto [info, x_val, dx_ad, dx_fd] = ad_and_fd(f, t0, s0);
      REQUIRE(info.full_rank());
      const LsqMat<double> A0 = f.A_at(t0, s0);
      const LsqVecR<double> b0 = f.b_at(t0, s0);
      REQUIRE_THAT(x_val, IsNear(lsq_solve(A0, b0), kTight));
      REQUIRE_THAT(dx_ad, IsNear(dx_fd, kFd));

      // The residual is non-zero (overdetermined, b generic) and its term matters: the
      // derivative without (AᵀA)⁻¹ dAᵀ r differs from FD by far more than FD's own error.
      const Eigen::VectorXd r = b0 - A0 * x_val;
      Eigen::MatrixXd dx_no_residual(k, kDirections);
      for (int d = 0; d < kDirections; ++d)
        dx_no_residual.col(d) = pinv_solve(A0, f.b[d + 1] - f.A[d + 1] * x_val);
      if (m > k) {
        REQUIRE(rejects(IsSmall(kDetectFactor * kFd), r.norm()));
        REQUIRE(rejects(IsNear(dx_fd, kDetectFactor * kFd), dx_no_residual));
      } else {
        // Square and invertible: r = 0 and the residual term vanishes.
        REQUIRE_THAT(r, IsNear(Eigen::VectorXd::Zero(m), kConditioned));
      }
    }
  }
}

TEST_CASE("control: a factorisation stored by the double solve and reused by the AD solve changes nothing", "[control][lsq][ad]") {
  std::mt19937_64 rng(4321);
  for (int trial = 0; trial < kTrials; ++trial) {
    const Family f = random_family(rng, 8, 6);
    LsqMat<ADX> A;
    LsqVecR<ADX> b;
    seed_family(f, 0.0, 0.0, A, b);
    LsqInfo info_fresh, info_double, info_reused;
    const LsqVecC<ADX> x_fresh = lsq_solve(A, b, &info_fresh);
    LsqFactor qr;
    const LsqVecC<double> x_double = lsq_solve(f.A_at(0, 0), f.b_at(0, 0), &info_double, &qr);
    const LsqVecC<ADX> x_reused = lsq_solve(A, b, &info_reused, &qr);
    CAPTURE(trial);
    REQUIRE(info_reused.rank == info_fresh.rank);
    REQUIRE(info_double.rank == info_fresh.rank);
    REQUIRE_THAT(info_reused.sigma_ratio, IsCloseRel(info_fresh.sigma_ratio, kTight));
    for (int j = 0; j < 6; ++j) {
      REQUIRE_THAT(x_reused(j).value(), IsClose(x_fresh(j).value(), kTight));
      REQUIRE_THAT(x_double(j), IsClose(x_fresh(j).value(), kTight));
      REQUIRE_THAT(x_reused(j).derivatives(), IsNear(x_fresh(j).derivatives(), kTight));
    }
  }
}

TEST_CASE("control: LsqInfo reports a rank drop", "[control][lsq][rank]") {
  std::mt19937_64 rng(999);
  for (int trial = 0; trial < kTrials; ++trial) {
    Eigen::MatrixXd A = random_vector<Eigen::Dynamic>(rng, 1.0, 8 * 6).reshaped(8, 6);
    const Eigen::VectorXd c = random_vector<Eigen::Dynamic>(rng, 1.0, 5);
    A.col(5) = A.leftCols(5) * c;  // column 5 in the span of the others
    LsqInfo info;
    lsq_solve(LsqMat<double>(A), LsqVecR<double>(random_vector<Eigen::Dynamic>(rng, 1.0, 8)), &info);
    CAPTURE(trial, info.sigma_ratio);
    REQUIRE(info.cols == 6);
    REQUIRE(info.rank == 5);
    REQUIRE_FALSE(info.full_rank());
    REQUIRE_THAT(info.sigma_ratio, IsSmall(kTight));
  }
}

TEST_CASE("control: the paper's image Jacobian (cond ~ 1100) is not truncated", "[control][lsq][rank][paper]") {
  Camera cam;
  cam.g_wc.p = Vec3d(0.47, 0.05, 1);
  cam.g_wc.R = Vec3d(1, -1, -1).asDiagonal();
  const std::vector<Vec3d> s{Vec3d(0.03, 0.03, 0), Vec3d(-0.03, 0.03, 0), Vec3d(-0.03, -0.03, 0), Vec3d(0.03, -0.03, 0)};
  Pose<double> g_wo;
  g_wo.p = Vec3d(0.47, 0.05, 0);
  const LsqMat<double> J = image_jacobian<double>(cam, s, cam.g_wc.inverse() * g_wo);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  const double cond = svd.singularValues()(0) / svd.singularValues()(5);
  CAPTURE(cond);
  REQUIRE_THAT(round_sig(cond, kTwoDigits), IsCloseRel(1100.0, kTight));  // 2 / 0.0018 = 1111

  LsqInfo info;
  std::mt19937_64 rng(1100);
  const Eigen::VectorXd x_true = random_vector<6>(rng);
  const LsqVecC<double> x = lsq_solve(J, LsqVecR<double>(J * x_true), &info);
  CAPTURE(info.sigma_ratio);
  REQUIRE(info.rank == 6);
  REQUIRE(info.full_rank());
  // Every component, including p_z, θ_x, θ_y (the small singular directions), comes back.
  REQUIRE_THAT(x, IsNear(x_true, kConditioned));
}

// ---- wide A (more unknowns than equations): the minimum-norm solution -------------------
// The body Jacobian of a 7-joint arm is 6×7: q̇_r = J_b† u_h is its minimum-norm solution
// (MODEL.md §6, redundancy).

TEST_CASE("control: lsq_solve of a wide A (double) is the minimum-norm solution", "[control][lsq][wide]") {
  std::mt19937_64 rng(1707);
  for (auto [m, k] : {std::pair{6, 7}, std::pair{3, 5}, std::pair{1, 7}}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const Family f = random_family(rng, m, k);
      LsqInfo info;
      const LsqVecC<double> x = lsq_solve(f.A_at(0, 0), f.b_at(0, 0), &info);
      CAPTURE(m, k, trial);
      REQUIRE(info.rank == m);
      REQUIRE(info.rows == m);
      REQUIRE(info.cols == k);
      REQUIRE(info.full_rank());
      REQUIRE(x.size() == k);
      // A x = b exactly (consistent), and x is the SVD's minimum-norm solution: any other
      // solution x + n (n in the null space) is longer.
      REQUIRE_THAT(f.A[0] * x, IsNear(f.b[0], kConditioned));
      REQUIRE_THAT(x, IsNear(pinv_solve(f.A[0], f.b[0]), kConditioned));
      const Eigen::MatrixXd Nsp = Eigen::FullPivLU<Eigen::MatrixXd>(f.A[0]).kernel();
      REQUIRE(Nsp.cols() == k - m);
      REQUIRE_THAT(Nsp.transpose() * x, IsNear(Eigen::VectorXd::Zero(k - m), kConditioned));
    }
  }
}

TEST_CASE("control: a wide A that loses row rank is reported", "[control][lsq][wide][rank]") {
  std::mt19937_64 rng(1708);
  Eigen::MatrixXd A = random_vector<Eigen::Dynamic>(rng, 1.0, 6 * 7).reshaped(6, 7);
  A.row(5) = 0.3 * A.row(0) - 2.0 * A.row(3);  // a task direction the arm cannot move in
  LsqInfo info;
  lsq_solve(LsqMat<double>(A), LsqVecR<double>(random_vector<Eigen::Dynamic>(rng, 1.0, 6)), &info);
  REQUIRE(info.rank == 5);
  REQUIRE_FALSE(info.full_rank());
  REQUIRE_THAT(info.sigma_ratio, IsSmall(kTight));
}

TEST_CASE("control: lsq_solve of a wide A (AD) gives the derivative of the double solve, null-space term included",
          "[control][lsq][wide][ad]") {
  std::mt19937_64 rng(1709);
  for (auto [m, k] : {std::pair{6, 7}, std::pair{3, 5}}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const Family f = random_family(rng, m, k);
      const double t0 = uniform(rng, -0.1, 0.1), s0 = uniform(rng, -0.1, 0.1);
      CAPTURE(m, k, trial, t0, s0);
      const auto [info, x_val, dx_ad, dx_fd] = ad_and_fd(f, t0, s0);
      REQUIRE(info.full_rank());
      const LsqMat<double> A0 = f.A_at(t0, s0);
      REQUIRE_THAT(x_val, IsNear(lsq_solve(A0, f.b_at(t0, s0)), kTight));
      REQUIRE_THAT(dx_ad, IsNear(dx_fd, kFd));
      // The part that leaves the row space, (I − A†A) dAᵀ(AAᵀ)⁻¹b, matters: without it the
      // derivative is far from the differences.
      Eigen::MatrixXd dx_row_space_only(k, kDirections);
      for (int d = 0; d < kDirections; ++d)
        dx_row_space_only.col(d) = pinv_solve(A0, f.b[d + 1] - f.A[d + 1] * x_val);
      REQUIRE(rejects(IsNear(dx_fd, kDetectFactor * kFd), dx_row_space_only));
    }
  }
}

TEST_CASE("control: lsq_solve on nested AD gives the exact second derivative, tall and wide",
          "[control][lsq][wide][ad][nested]") {
  // Inner direction d/dt, outer direction d/ds: the outer derivative of the inner derivative
  // is ∂²x/∂t∂s, compared with central differences in s of the first-order AD solve's d/dt.
  using Inner = Eigen::AutoDiffScalar<Eigen::VectorXd>;
  using Nested = Eigen::AutoDiffScalar<Eigen::Matrix<Inner, Eigen::Dynamic, 1>>;
  std::mt19937_64 rng(1710);
  for (auto [m, k] : {std::pair{8, 6}, std::pair{6, 7}}) {
    for (int trial = 0; trial < kTrials; ++trial) {
      const Family f = random_family(rng, m, k);
      const double t0 = uniform(rng, -0.1, 0.1), s0 = uniform(rng, -0.1, 0.1);
      CAPTURE(m, k, trial);
      const auto first_order_dt = [&](double s) {
        LsqMat<ADX> A(m, k);
        LsqVecR<ADX> b(m);
        const LsqMat<double> A0 = f.A_at(t0, s);
        const LsqVecR<double> b0 = f.b_at(t0, s);
        for (int i = 0; i < m; ++i) {
          // two directions, the second unused: a one-entry VectorXd trips GCC 12's -Warray-bounds
          b(i) = ADX(b0(i), Eigen::Vector2d(f.b[1](i), 0.0));
          for (int j = 0; j < k; ++j) A(i, j) = ADX(A0(i, j), Eigen::Vector2d(f.A[1](i, j), 0.0));
        }
        const LsqVecC<ADX> x = lsq_solve(A, b);
        Eigen::VectorXd dxdt(k);
        for (int j = 0; j < k; ++j) dxdt(j) = x(j).derivatives()(0);
        return dxdt;
      };
      // Nested seeds: value A(t0, s0) + inner ε_t A1 + outer ε_s A2 (+ ε_t ε_s · 0).
      LsqMat<Nested> A(m, k);
      LsqVecR<Nested> b(m);
      const LsqMat<double> A0 = f.A_at(t0, s0);
      const LsqVecR<double> b0 = f.b_at(t0, s0);
      const auto seed = [](double v, double dt, double ds) {
        Nested x;
        x.value() = Inner(v, Eigen::Vector2d(dt, 0.0));
        x.derivatives().resize(1);
        x.derivatives()(0) = Inner(ds, Eigen::VectorXd::Zero(2));
        return x;
      };
      for (int i = 0; i < m; ++i) {
        b(i) = seed(b0(i), f.b[1](i), f.b[2](i));
        for (int j = 0; j < k; ++j) A(i, j) = seed(A0(i, j), f.A[1](i, j), f.A[2](i, j));
      }
      LsqInfo info;
      const LsqVecC<Nested> x = lsq_solve(A, b, &info);
      REQUIRE(info.full_rank());
      Eigen::VectorXd d2x(k), dxdt(k), dxds(k);
      for (int j = 0; j < k; ++j) {
        dxdt(j) = x(j).value().derivatives()(0);
        dxds(j) = x(j).derivatives()(0).value();
        d2x(j) = x(j).derivatives()(0).derivatives()(0);
      }
      REQUIRE_THAT(dxdt, IsNear(first_order_dt(s0), kTight));
      const auto x_of_s = [&](double s) { return Eigen::VectorXd(lsq_solve(f.A_at(t0, s), f.b_at(t0, s))); };
      REQUIRE_THAT(dxds, IsNear(Eigen::VectorXd(fd_derivative(x_of_s, s0)), kFd));
      REQUIRE_THAT(d2x, IsNear(Eigen::VectorXd(fd_derivative(first_order_dt, s0)), kFd));
      REQUIRE(rejects(IsSmall(kDetectFactor * kFd), d2x.norm()));
    }
  }
}

namespace {
/// A = U diag(σ) Vᵀ (m×k, m ≥ k) with random orthonormal U, V and σ log-spaced from 1 to 1/cond.
Eigen::MatrixXd with_condition(std::mt19937_64& rng, int m, int k, double cond) {
  const Eigen::MatrixXd U = Eigen::HouseholderQR<Eigen::MatrixXd>(random_vector<Eigen::Dynamic>(rng, 1.0, m * k).reshaped(m, k))
                                .householderQ() * Eigen::MatrixXd::Identity(m, k);
  const Eigen::MatrixXd V = Eigen::HouseholderQR<Eigen::MatrixXd>(random_vector<Eigen::Dynamic>(rng, 1.0, k * k).reshaped(k, k))
                                .householderQ() * Eigen::MatrixXd::Identity(k, k);
  Eigen::VectorXd s(k);
  for (int i = 0; i < k; ++i) s(i) = std::pow(cond, -double(i) / std::max(1, k - 1));
  return U * s.asDiagonal() * V.transpose();
}
}  // namespace

TEST_CASE("control: the Gram route of lsq_solve equals the column-pivoted QR solve to rounding, and leaves "
          "ill-conditioned matrices to the QR",
          "[control][lsq][gram]") {
  std::mt19937_64 rng(2026);
  for (auto [m, k] : {std::pair{8, 6}, std::pair{6, 3}, std::pair{32, 7}, std::pair{7, 6}}) {
    for (bool wide : {false, true}) {
      if (wide && m > kLsqMaxCols) continue;  // Aᵀ would not fit LsqMat
      for (double cond : {10.0, 3e3, 1e6}) {
        const Eigen::MatrixXd T = with_condition(rng, m, k, cond);
        const LsqMat<double> A = wide ? Eigen::MatrixXd(T.transpose()) : T;
        // A consistent b (A x_true): the error of the solve is then ε cond(A) |x| for the
        // QR and the refined Gram route alike, ε cond(A)² |x| for the plain semi-normal equations.
        const LsqVecR<double> b = A * LsqVecC<double>(random_vector<Eigen::Dynamic>(rng, 1.0, A.cols()));
        LsqFactor f;
        LsqInfo info;
        lsq_factor(f, A, &info);
        const LsqVecC<double> x = lsq_apply(f, b);
        // The reference: the column-pivoted QR of A (tall) or Aᵀ (wide), as lsq.hpp uses it.
        LsqQR qr(wide ? LsqMat<double>(A.transpose()) : A);
        qr.setThreshold(std::numeric_limits<double>::epsilon() * std::max(A.rows(), A.cols()));
        const LsqVecC<double> x_qr = wide ? minnorm_apply(qr, b) : LsqVecC<double>(qr.solve(b));
        LsqInfo info_qr;
        lsq_factor_info(qr, static_cast<int>(A.rows()), static_cast<int>(A.cols()), &info_qr);
        CAPTURE(m, k, wide, cond, f.gram);
        REQUIRE(f.gram == (cond < 1e4));  // the route: the Gram matrix only for cond ≲ 1e4
        REQUIRE(info.full_rank());
        REQUIRE(info.rank == info_qr.rank);
        if (!f.gram) {
          REQUIRE(x == x_qr);  // the same solve, bit for bit
          REQUIRE(info.sigma_ratio == info_qr.sigma_ratio);
          continue;
        }
        // One refinement step: the error is of order ε cond(A), as the QR's; without it the
        // semi-normal equations are off by ε cond(A)² (3e3: ~1e-9 relative).
        REQUIRE((x - x_qr).norm() <= 100 * std::numeric_limits<double>::epsilon() * cond * x_qr.norm());
        // √(d_min/d_max) of the LDLT estimates 1/cond(A), more crudely than the QR's |r_kk|
        // ratio (Eigen's LDLT pivots on the diagonal it started with): within a factor 30 here.
        const double inv_cond = 1.0 / cond;
        REQUIRE(info.sigma_ratio >= inv_cond / 30);
        REQUIRE(info.sigma_ratio <= 30 * inv_cond);
        // (BᵀB)⁻¹ y: the same through either route.
        const LsqVecC<double> y = random_vector<Eigen::Dynamic>(rng, 1.0, k);
        const LsqVecC<double> g = gram_inverse_apply(f, y), g_qr = gram_inverse_apply(qr, y);
        REQUIRE((g - g_qr).norm() <= 100 * std::numeric_limits<double>::epsilon() * cond * cond * g_qr.norm());
      }
    }
  }
}
