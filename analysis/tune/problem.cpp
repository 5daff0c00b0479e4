// TuneProblem: the free gains, the initial conditions and the c*(K_e) ≥ c_req rows of
// MODEL.md §10 (the branches of D ≤ 0 followed from the start's global estimate of c*).
#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "scenario/format.hpp"
#include "tune/tune.hpp"

namespace vff {

namespace {
/// Refinement starts of D<=0 in the start's estimate of c* (the branches of the c* constraint).
constexpr int kBranchStarts = 8;
/// Two D<=0 minima whose level and ∂c/∂K_e agree to this (relative) are mirror images: one branch.
constexpr double kMirrorTol = 1e-6;
}  // namespace

TuneProblem::TuneProblem(const Model& m, const TuningSpec& spec, const roa::EstimatorRoaOptions& level_options)
    : model_(m), spec_(spec) {
  if (m.sim.loop != LoopKind::B) throw std::invalid_argument(m.source + ": tuning: needs simulation.model B");
  const GainLayout layout(m.plant.robot.dof());
  for (const std::string& name : spec.free)
    if (const auto g = gain_group_from_name(name))
      for (int j = 0; j < layout.count(*g); ++j) free_.push_back(layout.offset(*g) + j);
  std::sort(free_.begin(), free_.end());
  if (free_.empty()) throw std::invalid_argument(m.source + ": tuning.free: no gain to tune");
  starts_.push_back(m.init.g_ee);
  for (const auto& g : spec.extra_g_ee) starts_.push_back(g);
  if (level_constraint()) init_level(level_options);
}

struct TuneProblem::LevelCache {
  std::mutex mutex;
  std::map<std::array<double, 6>, Level> by_K_e;
};

void TuneProblem::init_level(const roa::EstimatorRoaOptions& o) {
  const double c_req = spec_.c_req;
  const std::string key = model_.source + ": tuning.c_req: ";
  // More refinement starts than `vff roa estimator` uses: each distinct D<=0 minimum is a branch to follow.
  roa::EstimatorRoaOptions o0 = o;
  if (o0.refine_per_condition > 0) o0.refine_per_condition = std::max(o0.refine_per_condition, kBranchStarts);
  level0_ = std::make_shared<const roa::EstimatorRoa>(roa::estimate_c_star(model_, o0));
  const roa::EstimatorRoa& R = *level0_;
  if (R.outcome == roa::EstimatorRoaOutcome::true_feature_behind_camera)
    throw std::invalid_argument(key + "the certified set is empty whatever K_e (" + R.message + ")");
  for (int q = 0; q < roa::kEstimatorConditions; ++q) {
    const roa::ConditionMinimum& cm = R.per_condition[q];
    if (q != static_cast<int>(roa::EstimatorCondition::D_nonpositive) && cm.found && cm.E < c_fixed_) {
      c_fixed_ = cm.E;
      fixed_binding_ = cm.condition;
    }
  }
  if (c_fixed_ < c_req)
    throw std::invalid_argument(key + shortest(c_req) + " exceeds " + shortest(c_fixed_) + ", the level at which " +
                                fixed_binding_ + " is violated, which does not depend on K_e: no gains can meet it");
  cache_ = std::make_shared<LevelCache>();
  level_opts_ = o;
  // The branches of D<=0: the distinct minima the refinement reached, lowest first (the
  // paper's symmetric features give ties: two branches at one level).
  std::vector<const roa::IpoptSolveRecord*> ends;
  for (const roa::IpoptSolveRecord& s : R.solves)
    if (s.condition == condition_name(roa::EstimatorCondition::D_nonpositive) && s.verified) ends.push_back(&s);
  std::stable_sort(ends.begin(), ends.end(), [](auto* a, auto* b) { return a->E_end < b->E_end; });
  // A mirror image (the same level and the same ∂c/∂K_e: D = Σ K_i e_i ê_i is unchanged when
  // e and ê flip together) is the same function of diagonal K_e: one row, not two identical ones.
  std::vector<std::pair<double, Vec6d>> seen;
  for (const roa::IpoptSolveRecord* s : ends) {
    bool distinct = true;
    for (const Pose<double>& b : branches_) distinct = distinct && roa::pose_distance(b, s->g_end) > roa::kDistinctMinima;
    if (!distinct) continue;
    const Vec6d d = roa::level_derivative(model_, s->g_end).dE_dK_e;
    for (const auto& [E, dE] : seen)
      distinct = distinct && !(std::abs(E - s->E_end) <= kMirrorTol * E && (d - dE).norm() <= kMirrorTol * dE.norm());
    if (!distinct) continue;
    seen.emplace_back(s->E_end, d);
    branches_.push_back(s->g_end);
  }
  const roa::ConditionMinimum& d0 = R.per_condition[static_cast<int>(roa::EstimatorCondition::D_nonpositive)];
  if (branches_.empty() && d0.found) branches_.push_back(d0.g_ee);  // refinement off: the sampled minimum
  const bool K_e_free = std::any_of(free_.begin(), free_.end(), [&](int i) { return i >= layout().offset(GainGroup::K_e); });
  if (!K_e_free && R.c_effective < c_req)
    throw std::invalid_argument(key + shortest(c_req) + " exceeds c* = " + shortest(R.c_effective) + " (" + R.binding +
                                ") and K_e is not in tuning.free: no tuned gain can change c*");
}

std::vector<double> TuneProblem::row_scales() const {
  std::vector<double> s;
  for (int c = 0; c < num_initial_conditions(); ++c) {
    s.insert(s.end(), 2 * int(tau_constraint()) + int(overshoot_constraint()), 1.0);
    if (terminal_constraint()) s.insert(s.end(), TunedLoop::kTerminalRows, 1.0 / spec_.terminal_error);
  }
  s.resize(static_cast<size_t>(num_constraints()), 1.0);  // the c* rows
  return s;
}

TuneProblem::Level TuneProblem::level(const std::vector<double>& k) const {
  if (!level0_) throw std::logic_error("TuneProblem::level: tuning.c_req is not set");
  const Model mk = with_gains(k);
  const Vec6d& K = mk.ctrl.gains.K_e;
  const std::array<double, 6> key{K(0), K(1), K(2), K(3), K(4), K(5)};
  {
    const std::lock_guard<std::mutex> lock(cache_->mutex);
    if (const auto it = cache_->by_K_e.find(key); it != cache_->by_K_e.end()) return it->second;
  }
  // Each branch of D<=0 followed from its minimiser at the start: a smooth function of K_e
  // (always from the same start, whatever was evaluated before).
  Level L;
  L.ok = true;
  L.c = c_fixed_;
  L.binding = fixed_binding_;
  for (const Pose<double>& start : branches_) {
    const roa::TrackedMinimum T = roa::track_minimum(mk, roa::EstimatorCondition::D_nonpositive, start, level_opts_);
    if (!T.ok) {
      L.ok = false;
      break;
    }
    L.branch_c.push_back(T.E);
    L.branch_dc.push_back(T.dE_dK_e);
    if (T.E < L.c) {
      L.c = T.E;
      L.binding = condition_name(roa::EstimatorCondition::D_nonpositive);
    }
  }
  const std::lock_guard<std::mutex> lock(cache_->mutex);
  cache_->by_K_e.emplace(key, L);
  return L;
}

TuneProblem TuneProblem::with_tolerances(double rtol, double atol) const {
  TuneProblem p = *this;
  p.spec_.rtol = rtol;
  p.spec_.atol = atol;
  return p;
}

std::vector<double> TuneProblem::initial_free() const {
  const std::vector<double> v = layout().pack(model_.ctrl.gains);
  std::vector<double> k;
  for (int i : free_) k.push_back(v[i]);
  return k;
}

void TuneProblem::bounds(std::vector<double>& lower, std::vector<double>& upper) const {
  lower.assign(free_.size(), spec_.lower);
  upper.assign(free_.size(), spec_.upper);
}

std::string TuneProblem::name(int i) const { return layout().name(free_[i]); }

Model TuneProblem::with_gains(const std::vector<double>& k) const {
  Model m = model_;
  std::vector<double> v = layout().pack(m.ctrl.gains);
  for (size_t j = 0; j < free_.size(); ++j) v[free_[j]] = k[j];
  m.ctrl.gains = layout().unpack(v);
  return m;
}

int TuneProblem::threads() const {
  const int hw = std::max(1u, std::thread::hardware_concurrency());
  const int want = spec_.threads > 0 ? spec_.threads : hw;
  return std::max(1, std::min(want, num_initial_conditions()));
}

}  // namespace vff
