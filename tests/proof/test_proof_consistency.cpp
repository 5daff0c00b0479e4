// The proven estimator level against what is known independently (analysis/proof, MODEL.md §9):
// a scenario whose c* is known in closed form (the depth condition binds), where the proof must
// come within a stated fraction of it from below; and a 41×41 slice of {E < c_lo} on which every
// start of the estimator alone keeps E non-increasing and |ê_R| ≤ 1 (the sampled check of the
// report, here a consistency test of the proof).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "common/study.hpp"
#include "lie/se3.hpp"
#include "proof/estimator_proof.hpp"
#include "roa/estimator.hpp"
#include "roa/estimator_system.hpp"
#include "scenario/scenario.hpp"

using namespace vff;

namespace {

const double kPi = std::acos(-1.0);

Model paper_with(const std::function<void(nlohmann::json&)>& edit, const std::string& name) {
  nlohmann::json echo = load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml").model.echo;
  edit(echo);
  return load_study_string(scenario_yaml(echo), name).model;
}

/// A 60 cm square target 1 m below the camera (cond(J) ≈ 11, against ≈ 1100 for the paper's
/// 6 cm one) with the estimated features' depth floor z_min = 0.95 m.
Model large_target() {
  return paper_with(
      [](nlohmann::json& e) {
        e["target"]["features"] = {{0.3, 0.3, 0}, {-0.3, 0.3, 0}, {-0.3, -0.3, 0}, {0.3, -0.3, 0}};
        e["camera"]["z_min"] = 0.95;
      },
      "paper_fig4.yaml with a 60 cm target and z_min 0.95");
}

/// The exact level of the depth condition. With g_co = ((0, 0, 1), R_x(π)) an estimated feature
/// lies at depth z_i = 1 − (s_i − p)·n, n = R e_z, so z_i ≤ z_min ⟺ (s_i − p)·n ≥ h = 1 − z_min.
/// The least rotation with R e_z = n turns by θ = ∠(e_z, n) (E's part 2 sin²(θ/2)); over the
/// azimuth, max_i s_i·n = a sin θ for features in the plane z = 0, a = max |s_i|; the least |p|
/// is h − a sin θ along −n. So c* = min_θ ½ max(0, h − a sin θ)² + 2 sin²(θ/2): a 1-D minimum,
/// found on a grid of 1e6 points and refined by golden section (the function is smooth and
/// unimodal on [0, π/2], where the minimum lies).
double depth_level(double h, double a) {
  auto f = [&](double t) {
    const double q = std::max(0.0, h - a * std::sin(t));
    return 0.5 * q * q + 2 * std::sin(t / 2) * std::sin(t / 2);
  };
  const int n = 1000000;
  const double step = (kPi / 2) / n;
  int best = 0;
  for (int i = 1; i <= n; ++i)
    if (f(i * step) < f(best * step)) best = i;
  double lo = std::max(0.0, (best - 1) * step), hi = (best + 1) * step;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int k = 0; k < 200; ++k) {
    const double a1 = hi - g * (hi - lo), b1 = lo + g * (hi - lo);
    (f(a1) < f(b1) ? hi : lo) = f(a1) < f(b1) ? b1 : a1;
  }
  return f(0.5 * (lo + hi));
}

}  // namespace

TEST_CASE("estimator proof: a known answer — c_lo lies below the exact level of the depth condition and within a third of it",
          "[proof][estimator][known_answer]") {
  const Model m = large_target();
  const proof::EstimatorData d = proof::estimator_data(m);
  REQUIRE(d.g_co.p.isApprox(Vec3d(0, 0, 1), 1e-12));
  REQUIRE(d.g_co.R.isApprox(Vec3d(1, -1, -1).asDiagonal().toDenseMatrix(), 1e-12));
  const double c_exact = depth_level(1 - 0.95, 0.3 * std::sqrt(2.0));
  // The sampled search (an upper bound, by sampling and Ipopt) finds the same level and names it.
  roa::EstimatorRoaOptions so;
  so.samples = 512;
  const roa::EstimatorRoa sampled = roa::estimate_c_star(m, so);
  CHECK(sampled.binding == "feature_behind_camera");
  CHECK(sampled.c_star >= c_exact * (1 - 1e-9));
  CHECK(sampled.c_star <= c_exact * (1 + 1e-4));
  // The proof, asked to reach twice the level, must find the boundary itself.
  proof::ProofOptions o;
  o.c_hi = 2 * c_exact;
  o.max_boxes = 8000;
  o.threads = 2;
  const proof::ProofResult r = proof::prove_estimator_level(d, o);
  std::printf("known answer: c_exact %.10g  sampled %.10g  c_in %.4g  c_lo %.6g (%.3f of c_exact)  boxes %ld  %s  %.1f s\n",
              c_exact, sampled.c_star, r.c_in, r.c_lo, r.c_lo / c_exact, r.boxes, r.resisting.c_str(), r.wall_time_s);
  CHECK(r.c_lo <= c_exact);
  CHECK(r.c_lo >= 0.35 * c_exact);  // 0.375 with this budget (deterministic); 20,000 boxes from c_hi give 0.66
}

namespace {

/// Starts of the estimator alone on a 41×41 grid of the slice θ (about x) × p (along y) of
/// g_ee — the ambiguous pair of a camera looking down z — that lie in {E < c}; each run for
/// 0.2 s. Counts those inside and those whose E rose (beyond the integrator's 1e-9 relative),
/// whose |ê_R| exceeded 1 or that did not finish.
struct SliceCheck {
  int inside = 0, violated = 0;
};

SliceCheck check_slice(const Model& m, double c) {
  Integrator integ;
  const double pmax = std::sqrt(2 * c), tmax = 2 * std::asin(std::sqrt(c / 2));
  SliceCheck s;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) {
      const double p = pmax * (i / 20.0 - 1), th = tmax * (j / 20.0 - 1);
      const Pose<double> g0 = make_pose<double>(Vec3d(0, p, 0), Vec3d(th, 0, 0));
      const double E0 = energy(g0);
      if (!(E0 < c) || E0 < 1e-15) continue;
      ++s.inside;
      const roa::EstimatorTrajectory tr = roa::simulate_estimator(m, g0, 0.2, 1e-3, integ);
      double rise = 0, eR = 0;
      for (size_t k = 1; k < tr.E.size(); ++k) rise = std::max(rise, tr.E[k] - tr.E[k - 1]);
      for (double e : tr.eR_norm) eR = std::max(eR, e);
      if (tr.outcome != "finished" || rise > 1e-9 * E0 || eR > 1.0 || !(tr.E.back() < E0)) ++s.violated;
    }
  return s;
}

}  // namespace

TEST_CASE("estimator proof: every start of a 41×41 slice inside {E < c_lo} keeps E non-increasing, and the check fails under flip_u_e",
          "[proof][estimator][slice]") {
  for (const Model& m : {paper_with([](nlohmann::json&) {}, "paper_fig4.yaml"), large_target()}) {
    proof::ProofOptions o;
    o.c_hi = 0.08;
    o.max_boxes = 3000;
    o.threads = 2;
    const proof::ProofResult r = proof::prove_estimator_level(proof::estimator_data(m), o);
    REQUIRE(r.c_lo > 0);
    const SliceCheck s = check_slice(m, r.c_lo);
    std::printf("slice of {E < %.4g}: %d starts inside, %d violated\n", r.c_lo, s.inside, s.violated);
    CHECK(s.inside > 1000);  // π/4 of the 1681 grid points
    CHECK(s.violated == 0);
  }
  // The same check on the broken estimator (u_e of the wrong sign) reports the rise.
  const Model bad = paper_with([](nlohmann::json& e) { e["controller"]["fault"] = "flip_u_e"; }, "paper_fig4.yaml with flip_u_e");
  const SliceCheck s = check_slice(bad, 8e-6);
  CHECK(s.violated == s.inside);
}
