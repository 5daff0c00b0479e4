// Following one minimum of a smooth condition as K_e changes, and its level's derivative
// with respect to K_e (the tuning's c*(K_e) ≥ c_req constraint, MODEL.md §10).
#include <stdexcept>

#include "roa/estimator.hpp"
#include "roa/estimator_eval.hpp"

namespace vff::roa {

using namespace est;

LevelDerivative level_derivative(const Model& m, const Pose<double>& g_min) {
  if (!finite_pose(g_min)) throw std::invalid_argument("level_derivative: g_min is not finite");
  const Context c = make_context(m);
  // h = D/(2 E k_s), D = Σ_i u_i e_i ê_i with u = ±K_e, k_s = mean|K_e|: at the solve's
  // KKT point ∇E + μ∇h = 0 (μ ≥ 0), and the optimal level moves with K_e as μ ∂h/∂K_e.
  const EstimatorDerivatives d = derivatives_at(c, g_min.R, Vec6d(g_min.p(0), g_min.p(1), g_min.p(2), 0, 0, 0));
  const Values<double> v = evaluate<double>(c, g_min);
  const double ks = c.k_scale, den = 2.0 * d.E * ks;
  const Vec6d dh = (d.dD - d.D / d.E * d.dE) / den;
  LevelDerivative L;
  L.multiplier = -d.dE.dot(dh) / dh.squaredNorm();
  L.kkt_residual = (d.dE + L.multiplier * dh).norm() / d.dE.norm();
  const double sign = estimator_gain_sign(m.ctrl.fault);
  const Vec6d& K = m.ctrl.gains.K_e;
  for (int i = 0; i < 6; ++i) {
    const double K_sign = K(i) > 0 ? 1.0 : (K(i) < 0 ? -1.0 : 0.0);
    const double dh_dK = sign * v.e(i) * v.e_hat(i) / den - d.D / (den * ks) * K_sign / 6.0;
    L.dE_dK_e(i) = L.multiplier * dh_dK;
  }
  return L;
}

TrackedMinimum track_minimum(const Model& m, EstimatorCondition cond, const Pose<double>& start,
                             const EstimatorRoaOptions& opt) {
  if (const std::string msg = opt.validate(); !msg.empty()) throw std::invalid_argument(msg);
  const int q = static_cast<int>(cond);
  if (q >= kSmoothConditions) throw std::invalid_argument("track_minimum: image_jacobian_rank_drop has no smooth minimum");
  if (!finite_pose(start)) throw std::invalid_argument("track_minimum: the start is not finite");
  const Context c = make_context(m);
  Search S(c, opt.e_min);
  ConditionMinimum best;
  TrackedMinimum T;
  T.solve = refine(c, q, {energy(start), start, "start"}, opt, S, best);
  if (!best.found) return T;
  T.ok = true;
  T.E = best.E;
  T.g_ee = best.g_ee;
  if (cond != EstimatorCondition::D_nonpositive) return T;  // E, |ê_R| and the depths do not depend on K_e
  const LevelDerivative d = level_derivative(m, best.g_ee);
  T.dE_dK_e = d.dE_dK_e;
  T.multiplier = d.multiplier;
  T.kkt_residual = d.kkt_residual;
  return T;
}

}  // namespace vff::roa
