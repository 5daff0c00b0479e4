#include "proof/estimator_box.hpp"

#include "proof/estimator_geometry.hpp"

#include <Eigen/LU>
#include <stdexcept>
#include <string>

namespace vff::proof {
namespace {

using geom::Frame;
using geom::frame_on;
using geom::min_depth;
using geom::tangent_map;
inline Vec3I to_interval(const Vec3d& a) { return geom::exact<Interval>(a); }

/// ê_e over X, enclosed twice and intersected (MODEL.md §9, "The proven level"): naively,
/// J(X)†(f − f̄(X)), and in the centred form around the box's centre x_c. With r = f − f̄,
/// A = JᵀJ, ê_c and ρ_c = r_c − J_c ê_c at x_c (J_cᵀρ_c = 0) and f̄(x) − f̄(x_c) =
/// −∫J(y)T(y)dt (x − x_c) along the segment y ∈ [x_c, x] ⊂ X:
///   ê(x) = ê_c + J(x)†(J_c − J(x)) ê_c + A(x)⁻¹ J(x)ᵀ ρ_c + [I + J(x)†(J(y) − J(x))] T(y) (x − x_c).
/// The wide enclosures of J(X)† and A(X)⁻¹ (their width grows with cond(J)² × the box) only
/// multiply differences of J, which vanish with the box, so that the leading term T (x − x_c)
/// is as tight as T: the naive form loses the identity J†J = I. One interval solve of the
/// normal equations on X serves both. False if it fails (A(X) not proven regular).
bool e_hat_on(const EstimatorData& d, const Frame& fx, const Vec6I& x, Vec6I& e_hat) {
  const int m = static_cast<int>(fx.J.rows());
  const MatXI Jt = fx.J.transpose();
  MatXI rhs(6, m + 7), sol;  // [Jᵀ | Jᵀ(f − f̄) | I]: J(X)†, the naive ê_e and A(X)⁻¹
  rhs.leftCols(m) = Jt;
  rhs.col(m) = Jt * (d.f - fx.fbar);
  rhs.rightCols(6) = MatXI::Identity(6, 6);
  if (!interval_solve(MatXI(Jt * fx.J), rhs, sol)) return false;
  e_hat = sol.col(m);
  Vec6I xc;
  for (int i = 0; i < 6; ++i) xc(i) = Interval(x(i).mid());
  const Frame fc = frame_on(d, xc);
  if (!fc.ok) return true;
  const MatXI Jct = fc.J.transpose();
  const VecXI rc = d.f - fc.fbar;
  MatXI ec;
  if (!interval_solve(MatXI(Jct * fc.J), MatXI(Jct * rc), ec)) return true;
  const VecXI rho = rc - fc.J * ec;
  const MatXI dJ1 = fc.J - fx.J;                          // J_c − J(x)
  const VecXI Jx_rho = Jct * rho - dJ1.transpose() * rho;  // J(x)ᵀρ_c, J_cᵀρ_c ∋ 0 kept as enclosed
  const MatXI Jpinv = sol.leftCols(m);
  MatXI M = Jpinv * MatXI(fx.J - fx.J);  // J(y) − J(x), y and x in X
  for (int i = 0; i < 6; ++i) M(i, i) += Interval(1.0);
  const Vec6I c = ec.col(0) + Jpinv * (dJ1 * ec.col(0)) + sol.rightCols(6) * Jx_rho + M * (tangent_map(fx.g) * (x - xc));
  for (int i = 0; i < 6; ++i) e_hat(i) = intersect(e_hat(i), c(i));  // both hold ê_e(x) for every x in X
  return true;
}
}  // namespace

Vec6I Box::intervals() const {
  Vec6I x;
  for (int i = 0; i < 6; ++i) x(i) = Interval(lo[static_cast<size_t>(i)], hi[static_cast<size_t>(i)]);
  return x;
}

std::pair<Box, Box> Box::split(const std::array<double, 6>& scale) const {
  size_t k = 0;
  for (size_t i = 1; i < 6; ++i)
    if ((hi[i] - lo[i]) / scale[i] > (hi[k] - lo[k]) / scale[k]) k = i;
  const double m = 0.5 * (lo[k] + hi[k]);
  Box a = *this, b = *this;
  a.hi[k] = m;
  b.lo[k] = m;
  return {a, b};
}

EstimatorData estimator_data(const Model& m) {
  const auto& s_true = m.plant.target.features;
  const auto& s_ctrl = m.ctrl.features;
  if (s_ctrl.size() != s_true.size() || s_true.size() < 3)
    throw std::invalid_argument("proof: the controller and the target need the same 3 or more features, got " +
                                std::to_string(s_ctrl.size()) + " and " + std::to_string(s_true.size()));
  EstimatorData d;
  d.g_co = m.g_co();
  d.features = s_ctrl;
  d.fx = m.ctrl.camera.fx;
  d.fy = m.ctrl.camera.fy;
  d.cx = m.ctrl.camera.cx;
  d.cy = m.ctrl.camera.cy;
  d.z_min = m.plant.camera.z_min;
  const double sign = estimator_gain_sign(m.ctrl.fault);
  for (int i = 0; i < 6; ++i) {
    if (!(m.ctrl.gains.K_e(i) > 0)) throw std::invalid_argument("proof: controller.K_e must be > 0");
    d.gain[static_cast<size_t>(i)] = sign * m.ctrl.gains.K_e(i);
  }
  // The true image with the plant's camera, enclosed from the doubles of g_co.
  const Camera& cam = m.plant.camera;
  const int n = static_cast<int>(s_true.size());
  d.f.resize(2 * n);
  for (int i = 0; i < n; ++i) {
    const Vec3I c = to_interval(d.g_co.p) + geom::exact<Interval>(d.g_co.R) * to_interval(s_true[static_cast<size_t>(i)]);
    d.f(2 * i) = Interval(cam.fx) * c(0) / c(2) + Interval(cam.cx);
    d.f(2 * i + 1) = Interval(cam.fy) * c(1) / c(2) + Interval(cam.cy);
  }
  return d;
}

bool interval_solve(const MatXI& A, const MatXI& B, MatXI& X) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd mid(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) mid(i, j) = A(i, j).mid();
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(mid);
  if (!lu.isInvertible()) return false;
  const Eigen::MatrixXd C = lu.inverse();  // any C: the elimination below is rigorous for it
  MatXI Ci(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) Ci(i, j) = Interval(C(i, j));
  MatXI M = Ci * A, R = Ci * B;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (M(k, k).has_zero() || M(k, k).is_empty()) return false;
    for (Eigen::Index i = k + 1; i < n; ++i) {
      const Interval l = M(i, k) / M(k, k);
      for (Eigen::Index j = k + 1; j < n; ++j) M(i, j) -= l * M(k, j);
      for (Eigen::Index j = 0; j < R.cols(); ++j) R(i, j) -= l * R(k, j);
    }
  }
  X.resize(n, B.cols());
  for (Eigen::Index i = n - 1; i >= 0; --i)
    for (Eigen::Index j = 0; j < R.cols(); ++j) {
      Interval s = R(i, j);
      for (Eigen::Index k = i + 1; k < n; ++k) s -= M(i, k) * X(k, j);
      X(i, j) = s / M(i, i);
    }
  return true;
}

Interval energy(const Box& b) {
  const Vec6I x = b.intervals();
  return Interval(0.5) * (sqr(x(0)) + sqr(x(1)) + sqr(x(2))) + Interval(2.0) * (sqr(x(3)) + sqr(x(4)) + sqr(x(5)));
}

namespace {

/// D and |ê_R|² from the box's ê_e.
void finish(const EstimatorData& d, const geom::BoxPose<Interval>& g, Enclosure& out) {
  out.D = Interval(0.0);
  for (int i = 0; i < 3; ++i) out.D += Interval(d.gain[static_cast<size_t>(i)]) * g.p(i) * out.e_hat(i);
  for (int i = 0; i < 3; ++i)
    out.D += Interval(d.gain[static_cast<size_t>(i + 3)]) * Interval(2.0) * g.w * g.u(i) * out.e_hat(i + 3);
  out.eR2 = sqr(out.e_hat(3)) + sqr(out.e_hat(4)) + sqr(out.e_hat(5));
}

}  // namespace

Enclosure enclose(const EstimatorData& d, const Box& b, bool full) {
  Enclosure out;
  const Vec6I x = b.intervals();
  const Frame fx = frame_on(d, x);
  out.E = energy(b);
  out.min_depth = min_depth(fx.e);
  if (!fx.ok || (!full && !(out.min_depth.lower() > d.z_min))) return out;
  // The cheap forms of e_hat_on first; the structured centred form (tight to first order, and
  // several times dearer per box) when they fail or do not prove D > 0 and |ê_R| < 1, intersected with them.
  out.solved = e_hat_on(d, fx, x, out.e_hat);
  if (out.solved) {
    finish(d, fx.g, out);
    if (!full && out.D.strictly_positive() && out.eR2.upper() < 1.0) return out;
  }
  Vec6I s;
  if (!structured_e_hat(d, b, s)) return out;
  for (int i = 0; i < 6; ++i) out.e_hat(i) = out.solved ? intersect(out.e_hat(i), s(i)) : s(i);  // both hold ê_e(x)
  out.solved = true;
  finish(d, fx.g, out);
  return out;
}

std::vector<MatXI> jacobian_derivatives(const EstimatorData& d, const Box& b) {
  using geom::IntervalAD;
  const Vec6I x = b.intervals();
  Eigen::Matrix<IntervalAD, 6, 1> xa;
  for (int i = 0; i < 6; ++i) {
    Vec6I e = Vec6I::Zero();
    e(i) = Interval(1.0);
    xa(i) = IntervalAD(x(i), e);
  }
  const geom::Estimate<IntervalAD> e = geom::estimate_on<IntervalAD>(d, geom::box_pose<IntervalAD>(xa));
  geom::VecX<IntervalAD> fbar;
  geom::MatX<IntervalAD> J;
  geom::image_and_jacobian<IntervalAD>(d, e, fbar, J);
  std::vector<MatXI> dJ(6, MatXI(J.rows(), 6));
  for (Eigen::Index r = 0; r < J.rows(); ++r)
    for (Eigen::Index c = 0; c < 6; ++c)
      for (int k = 0; k < 6; ++k) dJ[static_cast<size_t>(k)](r, c) = J(r, c).derivatives()(k);
  return dJ;
}

bool positive_definite(const Mat6I& S) {
  Mat6I L;
  Mat6I A;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) A(i, j) = Interval(0.5) * (S(i, j) + S(j, i));
  for (int j = 0; j < 6; ++j) {
    Interval s = A(j, j);
    for (int k = 0; k < j; ++k) s -= sqr(L(j, k));
    if (!s.strictly_positive()) return false;
    L(j, j) = sqrt(s);
    for (int i = j + 1; i < 6; ++i) {
      Interval t = A(i, j);
      for (int k = 0; k < j; ++k) t -= L(i, k) * L(j, k);
      L(i, j) = t / L(j, j);
    }
  }
  return true;
}

}  // namespace vff::proof
