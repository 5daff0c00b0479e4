// The §9 quantities of the estimator at one estimation error g_ee, in double and with exact
// forward-mode gradients (the functions every step of the c* search evaluates).
#include <cmath>
#include <limits>
#include <stdexcept>

#include "roa/estimator.hpp"
#include "roa/estimator_eval.hpp"

namespace vff::roa {
namespace est {

Context make_context(const Model& m) {
  const auto& s_true = m.plant.target.features;
  const auto& s_ctrl = m.ctrl.features;
  if (s_ctrl.size() != s_true.size())
    throw std::invalid_argument("estimator: controller has " + std::to_string(s_ctrl.size()) +
                                " features, the target " + std::to_string(s_true.size()));
  if (s_true.size() < 3)
    throw std::invalid_argument("estimator: need at least 3 features, got " + std::to_string(s_true.size()));
  Context c{m, m.g_co(), {}, {}, 1, m.plant.camera.z_min, 0, static_cast<int>(s_true.size())};
  c.min_depth_true = project_features(m.plant.camera, s_true, c.g_co, c.f_meas);
  const double sign = estimator_gain_sign(m.ctrl.fault);
  c.u_gain = sign * m.ctrl.gains.K_e;
  c.k_scale = m.ctrl.gains.K_e.cwiseAbs().mean();
  if (!(c.k_scale > 0)) throw std::invalid_argument("estimator: controller.K_e must be > 0");
  return c;
}

EstimatorPoint point_at(const Context& c, const Pose<double>& g_ee) {
  const Values<double> v = evaluate<double>(c, g_ee);
  EstimatorPoint p;
  p.E = v.E;
  p.D = v.D;
  p.eR_norm = std::sqrt(v.eR2);
  p.min_depth_est = std::numeric_limits<double>::infinity();
  for (int i = 0; i < c.features; ++i)
    if (v.depth[i] < p.min_depth_est) {
      p.min_depth_est = v.depth[i];
      p.shallowest_feature = i;
    }
  p.min_depth_true = c.min_depth_true;
  p.image_rank = v.info.rank;
  p.image_sigma_ratio = v.info.sigma_ratio;
  p.rank_ok = v.info.full_rank();
  p.e_e = v.e;
  p.e_hat_e = v.e_hat;
  p.violated[0] = !(p.D > 0);
  p.violated[1] = !(v.eR2 <= 1.0);
  p.violated[2] = !(p.min_depth_est > c.z_min);
  p.violated[3] = !p.rank_ok;
  return p;
}

/// g(x) = (p, R_ref exp(hat(w))) with x = (p, w) seeded as the 6 AD directions.
Pose<AD6> pose_of_x(const Mat3d& R_ref, const Vec6d& x) {
  Vec3<AD6> p, w;
  for (int i = 0; i < 3; ++i) {
    p(i) = AD6(x(i), 6, i);
    w(i) = AD6(x(3 + i), 6, 3 + i);
  }
  Pose<AD6> g;
  g.p = p;
  Mat3<AD6> Rr;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Rr(i, j) = AD6(R_ref(i, j));
  g.R = Rr * exp_so3<AD6>(w);
  return g;
}

Pose<double> pose_of_x_double(const Mat3d& R_ref, const Vec6d& x) {
  Pose<double> g;
  g.p = x.head<3>();
  g.R = R_ref * exp_so3<double>(Vec3d(x.tail<3>()));
  return g;
}

EstimatorDerivatives derivatives_at(const Context& c, const Mat3d& R_ref, const Vec6d& x) {
  EstimatorDerivatives d;
  const Values<AD6> v = evaluate<AD6>(c, pose_of_x(R_ref, x));
  d.E = v.E.value();
  d.D = v.D.value();
  d.eR2 = v.eR2.value();
  d.dE = v.E.derivatives();
  d.dD = v.D.derivatives();
  d.deR2 = v.eR2.derivatives();
  d.depth.resize(c.features);
  d.ddepth.resize(c.features);
  bool finite = std::isfinite(d.E) && std::isfinite(d.D) && std::isfinite(d.eR2) && d.dE.allFinite() &&
                d.dD.allFinite() && d.deR2.allFinite();
  for (int i = 0; i < c.features; ++i) {
    d.depth[i] = v.depth[i].value();
    d.ddepth[i] = v.depth[i].derivatives();
    finite = finite && std::isfinite(d.depth[i]) && d.ddepth[i].allFinite();
  }
  d.ok = finite && v.info.full_rank();
  return d;
}

EstimatorPoint Search::eval(const Pose<double>& g) {
  EstimatorPoint p = point_at(c, g);
  ++evaluations;
  energies.push_back(p.E);
  if (!(p.E >= e_min)) p.violated.fill(false);
  for (int k = 0; k < kEstimatorConditions; ++k)
    if (p.violated[k]) ++violating[k];
  return p;
}

bool lower_minimum(ConditionMinimum& cm, double E, const Pose<double>& g, const std::string& source) {
  if (!(E < cm.E)) return false;
  cm.found = true;
  cm.E = E;
  cm.g_ee = g;
  cm.source = source;
  return true;
}

}  // namespace est

using namespace est;

double pose_distance(const Pose<double>& a, const Pose<double>& b) {
  return (a.p - b.p).norm() + log_so3<double>(Mat3d(a.R.transpose() * b.R)).norm();
}

const char* condition_name(EstimatorCondition c) {
  switch (c) {
    case EstimatorCondition::D_nonpositive: return "D<=0";
    case EstimatorCondition::eR_outside_domain: return "|eR|>1";
    case EstimatorCondition::feature_behind_camera: return "feature_behind_camera";
    case EstimatorCondition::image_jacobian_rank_drop: return "image_jacobian_rank_drop";
  }
  return "unknown";
}

const char* outcome_name(EstimatorRoaOutcome o) {
  switch (o) {
    case EstimatorRoaOutcome::violation_found: return "violation_found";
    case EstimatorRoaOutcome::no_violation_found: return "no_violation_found";
    case EstimatorRoaOutcome::true_feature_behind_camera: return "true_feature_behind_camera";
  }
  return "unknown";
}

std::vector<std::string> EstimatorPoint::violated_names() const {
  std::vector<std::string> v;
  for (int k = 0; k < kEstimatorConditions; ++k)
    if (violated[k]) v.push_back(condition_name(static_cast<EstimatorCondition>(k)));
  return v;
}

EstimatorPoint estimator_point(const Model& m, const Pose<double>& g_ee) {
  if (!finite_pose(g_ee)) throw std::invalid_argument("estimator_point: g_ee is not finite");
  return point_at(make_context(m), g_ee);
}

EstimatorDerivatives estimator_derivatives(const Model& m, const Mat3d& R_ref, const Vec6d& x) {
  if (!x.allFinite() || !R_ref.allFinite()) throw std::invalid_argument("estimator_derivatives: x or R_ref is not finite");
  return derivatives_at(make_context(m), R_ref, x);
}

}  // namespace vff::roa
