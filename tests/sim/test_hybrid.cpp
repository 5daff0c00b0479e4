// The hybrid integrator's run limits: max_steps bounds a whole run (CV_ONE_STEP takes one
// step per CVode call, so CVODES's own per-call limit never fires), and a run whose steps
// shrink towards a singularity ends as a labelled failure instead of grinding on.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include "sim/hybrid.hpp"

using namespace vff;

namespace {
/// ẋ = −x: smooth, steps grow; a tiny step budget must still stop it.
struct Decay final : HybridSystem {
  int size() const override { return 1; }
  bool rhs(double, const double* x, int, double* xd) override {
    xd[0] = -x[0];
    return true;
  }
  bool on_roots(double, double*, int&, const int*, std::vector<Event>&) override { return false; }
};

/// ẋ = 1/√(t* − t): bounded x, unbounded ẋ at t*; the integrator's steps shrink without end
/// (as at the edge of (11)'s domain, where q̈_r grows like 1/√ of the distance).
struct SqrtSingular final : HybridSystem {
  static constexpr double kTStar = 0.5;
  int size() const override { return 1; }
  bool rhs(double t, const double*, int, double* xd) override {
    if (t >= kTStar) return false;
    xd[0] = 1.0 / std::sqrt(kTStar - t);
    return true;
  }
  bool on_roots(double, double*, int&, const int*, std::vector<Event>&) override { return false; }
};
/// ẋ = −sign(x): reaches 0 at t = 1 and then chatters about it (a sliding mode without a
/// mode switch): finite right-hand side everywhere, steps shrinking to nothing.
struct Chatter final : HybridSystem {
  int size() const override { return 1; }
  bool rhs(double, const double* x, int, double* xd) override {
    xd[0] = x[0] > 0 ? -1.0 : 1.0;
    return true;
  }
  bool on_roots(double, double*, int&, const int*, std::vector<Event>&) override { return false; }
};
}  // namespace

TEST_CASE("hybrid: a run that chatters is stopped as integration_stalled, near where it starts", "[sim][limits]") {
  Chatter sys;
  Integrator integ;
  IntegratorOptions o;
  o.t_end = 3;
  const RunResult r = integ.run(sys, {1.0}, 0, o);
  REQUIRE(r.outcome == RunOutcome::failed);
  INFO("outcome " << outcome_label(r) << " at t = " << r.t_final << " after " << r.stats.steps << " steps");
  CHECK(r.failure == EventKind::integration_stalled);
  CHECK(std::abs(r.t_final - 1.0) < 1e-3);
  CHECK(r.stats.steps < 100000);
}

TEST_CASE("hybrid: max_steps bounds the whole run, as a labelled too_many_steps failure", "[sim][limits]") {
  Decay sys;
  Integrator integ;
  IntegratorOptions o;
  o.t_end = 100;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  o.max_steps = 50;
  const RunResult r = integ.run(sys, {1.0}, 0, o);
  REQUIRE(r.outcome == RunOutcome::failed);
  CHECK(r.failure == EventKind::too_many_steps);
  CHECK(r.stats.steps <= 50);
  CHECK(r.t_final < o.t_end);
  CHECK(r.events.back().data.number("max_steps") == 50.0);
  o.max_steps = 2000000;
  const RunResult ok = integ.run(sys, {1.0}, 0, o);
  CHECK(ok.outcome == RunOutcome::finished);
  CHECK(ok.stats.steps > 50);
}

TEST_CASE("hybrid: steps shrinking at a singularity end the run in a labelled failure before it, quickly", "[sim][limits]") {
  SqrtSingular sys;
  Integrator integ;
  IntegratorOptions o;
  o.t_end = 1;
  o.rtol = 1e-8;
  o.atol = 1e-10;
  const RunResult r = integ.run(sys, {0.0}, 0, o);
  REQUIRE(r.outcome == RunOutcome::failed);
  INFO("outcome " << outcome_label(r) << " at t = " << r.t_final << " after " << r.stats.steps << " steps");
  CHECK(r.t_final <= SqrtSingular::kTStar);
  CHECK(r.t_final > 0.49);
  CHECK(r.stats.steps < 100000);
}

TEST_CASE("events: every kind has one name, and the name gives back the kind", "[sim][events]") {
  std::vector<std::string> seen;
  for (int k = 0; k <= static_cast<int>(EventKind::zeno); ++k) {
    const auto kind = static_cast<EventKind>(k);
    const std::string name = event_name(kind);
    INFO(k << ": " << name);
    CHECK(!name.empty());
    CHECK(event_kind(name) == kind);
    CHECK(std::find(seen.begin(), seen.end(), name) == seen.end());
    seen.push_back(name);
  }
  CHECK(std::string(event_name(EventKind::impact)) == "impact");
  CHECK(std::string(event_name(EventKind::integration_stalled)) == "integration_stalled");
  CHECK_FALSE(event_kind("impacts").has_value());
}

TEST_CASE("events: data keeps one value per key, in ascending key order, and integers as integers", "[sim][events]") {
  EventData d;
  d.set("tol", 1e-3);
  d.set("feature", 2);
  d.set("which", "true");
  d.set("qd", std::vector<double>{1.0, -2.0});
  d.set("tol", 2e-3);  // replaces
  REQUIRE(d.size() == 4);
  std::vector<std::string> keys;
  for (const auto& [k, v] : d) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"feature", "qd", "tol", "which"});
  CHECK(d.number("tol") == 2e-3);
  CHECK(std::holds_alternative<long long>(*d.find("feature")));
  CHECK(d.number("feature") == 2.0);
  CHECK_FALSE(d.number("which").has_value());
  CHECK_FALSE(d.number("missing").has_value());
  CHECK(d.find("missing") == nullptr);
}
