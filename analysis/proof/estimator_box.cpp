#include "proof/estimator_box.hpp"

#include <Eigen/LU>
#include <stdexcept>
#include <string>

namespace vff::proof {
namespace {

Mat3I hat_i(const Vec3I& a) {
  Mat3I m;
  m << Interval(0.0), -a(2), a(1), a(2), Interval(0.0), -a(0), -a(1), a(0), Interval(0.0);
  return m;
}

Mat3I to_interval(const Mat3d& a) {
  Mat3I m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = Interval(a(i, j));
  return m;
}

Vec3I to_interval(const Vec3d& a) { return Vec3I(Interval(a(0)), Interval(a(1)), Interval(a(2))); }

/// The pose of g_ee on the box: R(u), w, p, u.
struct BoxPose {
  Vec3I p, u;
  Interval w, u2;
  Mat3I R;
};

BoxPose box_pose(const Vec6I& x) {
  BoxPose g;
  g.p = x.head<3>();
  g.u = x.tail<3>();
  g.u2 = sqr(g.u(0)) + sqr(g.u(1)) + sqr(g.u(2));
  g.w = sqrt(Interval(1.0) - g.u2);
  const Interval diag = Interval(1.0) - Interval(2.0) * g.u2;  // w² − |u|²
  g.R = Interval(2.0) * (g.u * g.u.transpose()) + Interval(2.0) * g.w * hat_i(g.u);
  for (int i = 0; i < 3; ++i) g.R(i, i) += diag;
  return g;
}

/// The estimate ḡ_co = g_co g_ee⁻¹ on the box: its rotation, and each feature in the camera
/// frame, c_i = p_co + R_co Rᵀ (s_i − p).
struct Estimate {
  Mat3I Rbar;
  std::vector<Vec3I> c;
};

Estimate estimate_on(const EstimatorData& d, const BoxPose& g) {
  Estimate e;
  const Mat3I Rco = to_interval(d.g_co.R);
  const Vec3I pco = to_interval(d.g_co.p);
  const Mat3I Rt = g.R.transpose();
  e.Rbar = Rco * Rt;
  for (const Vec3d& s : d.features) e.c.push_back(pco + Rco * (Rt * (to_interval(s) - g.p)));
  return e;
}

/// f̄ and the image Jacobian J(ḡ_co) (MODEL.md §4) at the estimate.
void image_and_jacobian(const EstimatorData& d, const Estimate& e, VecXI& fbar, MatXI& J) {
  const int m = static_cast<int>(d.features.size());
  fbar.resize(2 * m);
  J.resize(2 * m, 6);
  for (int i = 0; i < m; ++i) {
    const Vec3I& c = e.c[static_cast<size_t>(i)];
    const Interval iz = Interval(1.0) / c(2);
    const Interval xz = c(0) * iz, yz = c(1) * iz;
    fbar(2 * i) = Interval(d.fx) * xz + Interval(d.cx);
    fbar(2 * i + 1) = Interval(d.fy) * yz + Interval(d.cy);
    Eigen::Matrix<Interval, 2, 3> P;
    P << Interval(d.fx) * iz, Interval(0.0), -(Interval(d.fx) * iz * xz), Interval(0.0), Interval(d.fy) * iz,
        -(Interval(d.fy) * iz * yz);
    const Eigen::Matrix<Interval, 2, 3> PR = P * e.Rbar;
    J.block(2 * i, 0, 2, 3) = PR;
    J.block(2 * i, 3, 2, 3) = -(PR * hat_i(to_interval(d.features[static_cast<size_t>(i)])));
  }
}

Interval min_depth(const Estimate& e) {
  Interval z = e.c.front()(2);
  for (const Vec3I& c : e.c)
    if (c(2).lower() < z.lower()) z = c(2);
  return z;
}


/// T(x) with ∂f̄/∂x = −J(ḡ) T(x): Ad_g blockdiag(Rᵀ, Ω(u)) = [[I, hat(p) R Ω], [0, R Ω]], Ω(u) =
/// 2 (w I + u uᵀ/w − hat(u)) the body angular velocity of R(u) under δu.
MatXI tangent_map(const BoxPose& g) {
  Mat3I Om = Interval(2.0) * ((g.u * g.u.transpose()) / g.w - hat_i(g.u));
  for (int i = 0; i < 3; ++i) Om(i, i) += Interval(2.0) * g.w;
  const Mat3I ROm = g.R * Om;
  MatXI T = MatXI::Zero(6, 6);
  for (int i = 0; i < 3; ++i) T(i, i) = Interval(1.0);
  T.block(0, 3, 3, 3) = hat_i(g.p) * ROm;
  T.block(3, 3, 3, 3) = ROm;
  return T;
}

/// Everything the enclosures read at x ∈ X: the pose, the estimate, f̄ and J.
struct Frame {
  BoxPose g;
  Estimate e;
  VecXI fbar;
  MatXI J;
  bool ok = false;  ///< every estimated depth strictly positive (else f̄ is unbounded)
};

Frame frame_on(const EstimatorData& d, const Vec6I& x) {
  Frame f;
  f.g = box_pose(x);
  f.e = estimate_on(d, f.g);
  f.ok = min_depth(f.e).strictly_positive();
  if (f.ok) image_and_jacobian(d, f.e, f.fbar, f.J);
  return f;
}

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
    const Vec3I c = to_interval(d.g_co.p) + to_interval(d.g_co.R) * to_interval(s_true[static_cast<size_t>(i)]);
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

Enclosure enclose(const EstimatorData& d, const Box& b) {
  Enclosure out;
  const Vec6I x = b.intervals();
  const Frame fx = frame_on(d, x);
  const BoxPose& g = fx.g;
  out.E = energy(b);
  out.min_depth = min_depth(fx.e);
  if (!fx.ok) return out;
  out.solved = e_hat_on(d, fx, x, out.e_hat);
  if (!out.solved) return out;
  out.D = Interval(0.0);
  for (int i = 0; i < 3; ++i) out.D += Interval(d.gain[static_cast<size_t>(i)]) * g.p(i) * out.e_hat(i);
  for (int i = 0; i < 3; ++i)
    out.D += Interval(d.gain[static_cast<size_t>(i + 3)]) * Interval(2.0) * g.w * g.u(i) * out.e_hat(i + 3);
  out.eR2 = sqr(out.e_hat(3)) + sqr(out.e_hat(4)) + sqr(out.e_hat(5));
  return out;
}

bool quadratic_form(const EstimatorData& d, const Box& b, Mat6I& S, Mat6I& B) {
  const Frame fx = frame_on(d, b.intervals());
  if (!fx.ok) return false;
  const BoxPose& g = fx.g;
  const MatXI T = tangent_map(g);
  const MatXI Jt = fx.J.transpose();
  MatXI Jpinv;
  if (!interval_solve(MatXI(Jt * fx.J), Jt, Jpinv)) return false;
  // ê_e = B x with B = J(x)† ∫J(tx)T(tx)dt (f − f̄(x) = f̄(0) − f̄(x)): enclosed both as
  // [J†][J][T] and, keeping J(x)†J(x) = I, as [I + J†(J(X) − J(X))][T]; both hold B.
  const MatXI naive = Jpinv * (fx.J * T);
  MatXI M = Jpinv * MatXI(fx.J - fx.J);
  for (int i = 0; i < 6; ++i) M(i, i) += Interval(1.0);
  const MatXI kept = M * T;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      B(i, j) = intersect(naive(i, j), kept(i, j));
      const Interval n = i < 3 ? Interval(1.0) : Interval(2.0) * g.w;
      S(i, j) = Interval(d.gain[static_cast<size_t>(i)]) * n * B(i, j);
    }
  return true;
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
