// The structured enclosures of the proven level (MODEL.md §9, "The proven level"): on a box X
// ∋ 0 (the inner stage), the matrices B(x) = ∫J(x)†J(tx)T(tx)dt with ê_e = B(x) x, and so S(x)
// with D = xᵀS(x)x; on any box, ê_e around the box's centre x_c.
//
// The image Jacobian of a small, distant target is ill-conditioned (cond ≈ 1100 on the paper's
// scenario), so any enclosure of J(X)† or (JᵀJ)⁻¹ over a box widens as cond² × the box and
// stops being regular at a half-width of about 1e-3. The structured forms never enclose them:
// with a point x₀ of X (0 or the centre), J₀ = J(x₀), C₀ its floating pseudo-inverse (any
// matrix would do: the identities are exact) and P₀ = I − J₀C₀, J(x) = J₀L(x) + F(x) with
// L = C₀J (6×6, ≈ I, varying as O(1)·|x − x₀|: C₀∂J keeps the structure of J) and F = P₀J
// (small: the part of J's change outside range J₀). Then, exactly, for any v,
//   J(x)†v = L(x)⁻¹ (A₀ + H)⁻¹ L(x)⁻ᵀ J(x)ᵀv,   A₀ = J₀ᵀJ₀,   H = L⁻ᵀ(LᵀJ₀ᵀF + FᵀJ₀L + FᵀF)L⁻¹,
//   J(x)ᵀv = LᵀJ₀ᵀv + Fᵀv,   J(x)†J(y) = L(x)⁻¹L(y) + J(x)†Φ,   Φ = F(y) − F(x)L(x)⁻¹L(y),
// in which J₀ᵀP₀ vanishes up to rounding and F, Φ are small: the only ill-conditioned solve,
// with A₀ + H, is a point matrix plus a second-order perturbation. Differences of J along a
// segment come from the mean-value theorem with ∂J/∂x enclosed by interval forward-mode AD
// (jacobian_derivatives).
#include <Eigen/Cholesky>
#include <cstdio>
#include <cstdlib>

#include "proof/estimator_box.hpp"
#include "proof/estimator_geometry.hpp"

namespace vff::proof {
namespace {

MatXI identity(Eigen::Index n) { return MatXI::Identity(n, n); }

/// The decomposition J(x) = J₀L(x) + F(x) around x₀ on the box, and what both forms share.
/// For x, y on a segment from x₀ in X: J(x) − J₀ = Σ (x − x₀)_k ∂_kJ(ξ), and y − x₀ = t(x − x₀)
/// gives J(y) − J(x) = −(1 − t) Σ (x − x₀)_k ∂_kJ(ξ'), with (1 − t)(x − x₀)_k ∈ X_k − x₀,k (which
/// holds 0).
struct Structure {
  MatXI J0, J0tP0, P0, C;
  MatXI L, F, J0tF, Linv, dL, Phi, J0tPhi, AH;
  bool ok = false;
};

Structure structure(const EstimatorData& d, const Box& b, const geom::Frame& fx, const geom::Frame& f0, const Vec6I& dx) {
  Structure s;
  s.J0 = f0.J;
  const Eigen::Index m = s.J0.rows();
  Eigen::MatrixXd J0m(m, 6);
  for (Eigen::Index r = 0; r < m; ++r)
    for (Eigen::Index c = 0; c < 6; ++c) J0m(r, c) = s.J0(r, c).mid();
  const Eigen::MatrixXd C0 = (J0m.transpose() * J0m).ldlt().solve(J0m.transpose());
  if (!C0.allFinite()) return s;
  s.C.resize(6, m);
  for (Eigen::Index r = 0; r < 6; ++r)
    for (Eigen::Index c = 0; c < m; ++c) s.C(r, c) = Interval(C0(r, c));
  s.P0 = identity(m) - s.J0 * s.C;
  const MatXI J0t = s.J0.transpose();
  s.J0tP0 = J0t * s.P0;  // ≈ 0: kept together so that the cancellation is not lost
  const std::vector<MatXI> dJ = jacobian_derivatives(d, b);
  MatXI SL = MatXI::Zero(6, 6), SF = MatXI::Zero(m, 6), SJP = MatXI::Zero(6, 6);
  for (int k = 0; k < 6; ++k) {
    const MatXI& dk = dJ[static_cast<size_t>(k)];
    SL += dx(k) * MatXI(s.C * dk);
    SF += dx(k) * MatXI(s.P0 * dk);
    SJP += dx(k) * MatXI(s.J0tP0 * dk);
  }
  s.L = s.C * s.J0 + SL;       // ∋ L(x)
  s.F = s.P0 * s.J0 + SF;      // ∋ F(x)
  s.J0tF = s.J0tP0 * fx.J;     // ∋ J₀ᵀF(x) = J₀ᵀP₀J(x)
  if (!interval_solve(s.L, identity(6), s.Linv)) return s;
  s.dL = s.Linv * MatXI(-SL);  // ∋ L(x)⁻¹L(y) − I
  s.Phi = -SF - s.F * s.dL;    // ∋ F(y) − F(x) − F(x)(L(x)⁻¹L(y) − I)
  s.J0tPhi = -SJP - s.J0tF * s.dL;
  const MatXI Lt = s.L.transpose();
  const MatXI N = Lt * s.J0tF + MatXI(s.J0tF.transpose() * s.L) + s.F.transpose() * s.F;
  s.AH = J0t * s.J0 + s.Linv.transpose() * MatXI(N * s.Linv);
  s.ok = true;
  return s;
}

/// J(x)†v from the enclosures of J₀ᵀv and v (columns), false if the solve with A₀ + H fails.
bool pinv_apply(const Structure& s, const MatXI& J0tv, const MatXI& v, MatXI& out) {
  const MatXI Jtv = s.L.transpose() * J0tv + s.F.transpose() * v;
  MatXI w;
  if (!interval_solve(s.AH, MatXI(s.Linv.transpose() * Jtv), w)) return false;
  out = s.Linv * w;
  return true;
}

}  // namespace

bool quadratic_form(const EstimatorData& d, const Box& b, Mat6I& S, Mat6I& B) {
  const geom::Frame fx = geom::frame_on(d, b.intervals());
  const geom::Frame f0 = geom::frame_on(d, Vec6I::Zero());
  if (!fx.ok || !f0.ok) return false;
  const Structure s = structure(d, b, fx, f0, b.intervals());
  MatXI corr;
  if (!s.ok || !pinv_apply(s, s.J0tPhi, s.Phi, corr)) return false;
  const MatXI Bi = (identity(6) + s.dL + corr) * geom::tangent_map(fx.g);  // ∋ ∫J(x)†J(tx)dt T(tx)
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      B(i, j) = Bi(i, j);
      const Interval n = i < 3 ? Interval(1.0) : Interval(2.0) * fx.g.w;
      S(i, j) = Interval(d.gain[static_cast<size_t>(i)]) * n * B(i, j);
    }
  return true;
}

bool structured_e_hat(const EstimatorData& d, const Box& b, Vec6I& e_hat) {
  const Vec6I x = b.intervals();
  Vec6I xc;
  for (int i = 0; i < 6; ++i) xc(i) = Interval(x(i).mid());
  const geom::Frame fx = geom::frame_on(d, x), fc = geom::frame_on(d, xc);
  if (!fx.ok || !fc.ok) return false;
  const Vec6I dx = x - xc;
  const Structure s = structure(d, b, fx, fc, dx);
  if (!s.ok) return false;
  // r(x) = r_c + ∫J(y)T(y)dt (x − x_c); r_c = J_c ê_c + ρ_c with ê_c = C₀r_c, ρ_c = P₀r_c; and
  // J(x)†J_c = (I − J(x)†F(x)) L(x)⁻¹, so that
  //   ê(x) = L⁻¹ê_c + ∫L(x)⁻¹L(y)T(y)dt (x − x_c) + J(x)†v,
  //   v = ρ_c − F(x)L(x)⁻¹ê_c + ∫Φ(y)T(y)dt (x − x_c).
  const VecXI rc = d.f - fc.fbar;
  const VecXI ec = s.C * rc, rho = s.P0 * rc;
  const MatXI T = geom::tangent_map(fx.g);
  const VecXI Tdx = T * dx;
  const VecXI Le = s.Linv * ec;
  const VecXI v = rho - s.F * Le + s.Phi * Tdx;
  const VecXI J0tv = s.J0tP0 * rc - s.J0tF * Le + s.J0tPhi * Tdx;
  MatXI corr;
  if (!pinv_apply(s, J0tv, v, corr)) return false;
  e_hat = Le + Tdx + s.dL * Tdx + corr.col(0);
  return true;
}

}  // namespace vff::proof
