// Internal to analysis/roa: the §9 functions of g_ee on double and AD scalars, and the
// bookkeeping of the c* search, shared by the estimator's translation units. Not an API.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "closed_loop/closed_loop.hpp"
#include "roa/estimator.hpp"

namespace vff::roa::est {

using AD6 = Eigen::AutoDiffScalar<Vec6d>;
inline const double kPi = std::acos(-1.0);
inline constexpr int kSmoothConditions = 3;  // D<=0, |eR|>1, feature_behind_camera

/// What every evaluation needs, built once per model.
struct Context {
  const Model& m;
  Pose<double> g_co;          ///< true target in the camera frame
  VecImg<double> f_meas;      ///< measured image f(g_co)
  Vec6d u_gain;               ///< ±K_e (sign of the flip_u_e fault included)
  double k_scale = 1;         ///< mean |K_e|: D / k_scale is O(E)
  double z_min = 1e-3;        ///< [m]
  double min_depth_true = 0;  ///< [m]
  int features = 0;
};

/// \throws std::invalid_argument if the controller and the target have different feature
/// counts (or fewer than 3), or K_e is not > 0.
Context make_context(const Model& m);

/// The §9 functions of g_ee on double or AD6.
template <class S> struct Values {
  S E, D, eR2;
  std::array<S, kMaxFeatures> depth;
  Vec6<S> e, e_hat;
  LsqInfo info;
};

template <class S> Values<S> evaluate(const Context& c, const Pose<S>& g_ee) {
  Values<S> v;
  const Pose<S> gbar_co = c.g_co.template cast<S>() * g_ee.inverse();
  estimate_error<S>(c.m.ctrl, gbar_co, c.f_meas, v.e_hat, &v.info);
  v.e = err(g_ee);
  v.E = energy(g_ee);
  v.D = S(0);
  for (int i = 0; i < 6; ++i) v.D += v.e(i) * S(c.u_gain(i)) * v.e_hat(i);
  v.eR2 = v.e_hat.template tail<3>().squaredNorm();
  for (int i = 0; i < c.features; ++i) v.depth[i] = gbar_co.act(Vec3<S>(c.m.ctrl.features[i].template cast<S>()))(2);
  return v;
}

inline bool finite_pose(const Pose<double>& g) { return g.p.allFinite() && g.R.allFinite(); }

/// The §9 quantities at g_ee (estimator_point without the checks).
EstimatorPoint point_at(const Context& c, const Pose<double>& g_ee);
/// g(x) = (p, R_ref exp(hat(w))) for x = (p, w) [m, rad].
Pose<double> pose_of_x_double(const Mat3d& R_ref, const Vec6d& x);
/// estimator_derivatives without the checks.
EstimatorDerivatives derivatives_at(const Context& c, const Mat3d& R_ref, const Vec6d& x);

struct Candidate {
  double E;
  Pose<double> g;
  std::string source;
};

/// Collects every evaluation: counts, E values (for "none below c*"), per-condition minima.
struct Search {
  Search(const Context& ctx, double e) : c(ctx), e_min(e) {}
  const Context& c;
  double e_min;
  long evaluations = 0;
  std::vector<double> energies;
  std::array<long, kEstimatorConditions> violating{};
  std::array<std::vector<Candidate>, kEstimatorConditions> candidates;

  /// Evaluates g; a point with E < e_min counts as g = I (violates nothing).
  EstimatorPoint eval(const Pose<double>& g);
};

/// Makes (E, g) the minimum of `cm` if it is lower; \return whether it was.
bool lower_minimum(ConditionMinimum& cm, double E, const Pose<double>& g, const std::string& source);

/// One refinement solve of condition `cond` (< kSmoothConditions) from `start`; its point is
/// evaluated through S, and if it violates `cond` below best.E it becomes `best`.
IpoptSolveRecord refine(const Context& c, int cond, const Candidate& start, const EstimatorRoaOptions& opt,
                        Search& S, ConditionMinimum& best);

}  // namespace vff::roa::est
