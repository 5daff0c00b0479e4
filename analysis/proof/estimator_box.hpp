// Rigorous enclosures of the estimator's §9 functions over a box of estimation errors g_ee
// (MODEL.md §9, "The proven level"): E, D, |ê_R|², the estimated features' depths, and the
// matrix S of the quadratic form D(x) = xᵀ S(x) x on a box that holds g_ee = I.
//
// Coordinates x = (p, u) ∈ R⁶ of g_ee = (p, R(u)): p the position, u the vector part of the
// rotation's unit quaternion with w = √(1 − |u|²) ≥ 0, so that R = (1 − 2|u|²) I + 2uuᵀ +
// 2w hat(u), e_R(R) = 2w u, φ(R) = 2|u|² and E = ½|p|² + 2|u|² — no transcendental function.
#pragma once

#include <array>
#include <vector>

#include "closed_loop/model.hpp"
#include "proof/interval.hpp"

namespace vff::proof {

using Vec3I = Eigen::Matrix<Interval, 3, 1>;
using Vec6I = Eigen::Matrix<Interval, 6, 1>;
using Mat3I = Eigen::Matrix<Interval, 3, 3>;
using Mat6I = Eigen::Matrix<Interval, 6, 6>;
using MatXI = Eigen::Matrix<Interval, Eigen::Dynamic, Eigen::Dynamic>;
using VecXI = Eigen::Matrix<Interval, Eigen::Dynamic, 1>;

/// A box of x = (p, u): lo ≤ x ≤ hi componentwise.
struct Box {
  std::array<double, 6> lo{}, hi{};
  Vec6I intervals() const;
  /// The half of the box below (first) or above the midpoint of its widest side, widths scaled
  /// by `scale` (position [m] against quaternion units) in the choice.
  std::pair<Box, Box> split(const std::array<double, 6>& scale) const;
};

/// The fixed data of the enclosures (from the model, in doubles taken as exact).
struct EstimatorData {
  Pose<double> g_co;               ///< the true target in the camera frame
  std::vector<Vec3d> features;     ///< the controller's s_i
  double fx = 1, fy = 1, cx = 0, cy = 0;  ///< the controller's intrinsics
  VecXI f;                         ///< the true image f(g_co) with the plant's camera (enclosed)
  std::array<double, 6> gain{};    ///< ±K_e (the flip_u_e fault's sign included)
  double z_min = 1e-3;             ///< [m]
};

/// \throws std::invalid_argument as roa's make_context (feature counts, K_e).
EstimatorData estimator_data(const Model& m);

/// What an enclosure proved on its box.
struct Enclosure {
  Interval E, D, eR2, min_depth;
  Vec6I e_hat;        ///< ê_e
  bool solved = false;  ///< the normal equations' interval solve succeeded (JᵀJ regular on the box)
};

/// E = ½|p|² + 2|u|² over the box (what enclose() gives as E, without the rest).
Interval energy(const Box& b);

/// E, D, |ê_R|² and the estimated features' depths over the box; ê_e = J†(f − f̄) enclosed
/// naively, in a centred form and in the structured centred form (MODEL.md §9). With full =
/// false (the proof's use) it stops as soon as the verdict is known: at a depth ≤ z_min, or
/// when the cheaper forms already prove D > 0 and |ê_R| < 1.
Enclosure enclose(const EstimatorData& d, const Box& b, bool full = true);

/// On a box X that holds x = 0 (convex), the matrices S(x) with D(x) = xᵀS(x)x for every x ∈ X
/// are enclosed by [S] = ±[N] K_e [B], [N] = diag(1, 1, 1, 2w, 2w, 2w), and [B] ∋ B(x) =
/// ∫J(x)†J(tx)T(tx)dt (the mean-value theorem along [0, x] ⊂ X: ê_e = B(x) x), the
/// intersection of three enclosures (estimator_box.cpp). False if a solve failed.
bool quadratic_form(const EstimatorData& d, const Box& b, Mat6I& S, Mat6I& B);

/// ê_e over the box in the structured centred form (estimator_structured.cpp), tight to first
/// order in the box's width however ill-conditioned J is. False if a solve fails.
bool structured_e_hat(const EstimatorData& d, const Box& b, Vec6I& e_hat);

/// The six matrices ∂J/∂x_k of the image Jacobian J(ḡ_co(x)), enclosed over the box (interval
/// forward-mode AD through the same evaluation as J).
std::vector<MatXI> jacobian_derivatives(const EstimatorData& d, const Box& b);

/// Interval Cholesky of the symmetric part of [S]: true if every pivot is strictly positive, so
/// that every symmetric matrix (M + Mᵀ)/2 with M ∈ [S] is positive definite.
bool positive_definite(const Mat6I& S);

/// Solve [A] X = [B] (A n×n) by interval Gauss elimination preconditioned with mid(A)⁻¹:
/// X holds A⁻¹B for every A ∈ [A], B ∈ [B]. False if a pivot holds 0 (or mid(A) is singular).
bool interval_solve(const MatXI& A, const MatXI& B, MatXI& X);

}  // namespace vff::proof
