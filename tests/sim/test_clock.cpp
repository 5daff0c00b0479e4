// The hybrid integrator's clock (HybridSystem::next_clock_time / advance_clock): a sampled-data
// system is integrated exactly between its sample times, the rows on both sides of a change
// are written with the clock state of each, a root function that the change takes across zero
// is an event at the clock time itself, and a clock time that changes nothing costs no restart.
#include <catch2/catch.hpp>

#include <cmath>
#include <variant>
#include <vector>

#include "sim/hybrid.hpp"

using namespace vff;

namespace {

/// ẋ = u_k on [k h, (k+1) h) with u_k = −x(k h) (a sampled proportional loop): exactly
/// x((k+1) h) = (1 − h) x(k h). With `flip`, u_k = ±1 by the parity of k instead, and the
/// root function g = u_k (both directions) changes sign at every clock time only.
struct Sampled final : HybridSystem {
  double h = 0.25;
  bool flip = false, idle = false;
  long k = 0;
  double u = 0;
  int size() const override { return 1; }
  int num_roots() const override { return flip ? 1 : 0; }
  bool rhs(double, const double*, int, double* xd) override {
    xd[0] = u;
    return true;
  }
  void roots(double, const double*, int, double* g) override { g[0] = u; }
  bool on_roots(double t, double*, int&, const int* found, std::vector<Event>& events) override {
    Event e;
    e.t = t;
    e.kind = EventKind::small_angle_domain_left;  // any non-terminal kind: the test reads its time
    e.data.set("direction", found[0]);
    events.push_back(e);
    return false;
  }
  double next_clock_time(double) const override { return static_cast<double>(k + 1) * h; }
  bool advance_clock(double, const double* x, int) override {
    ++k;
    if (idle) return false;
    u = flip ? (k % 2 == 0 ? 1.0 : -1.0) : -x[0];
    return true;
  }
  vff::ClockState clock_state() const override { return {k, 0, 0}; }
  void set_clock_state(const vff::ClockState& v) override { k = v[0]; }
  void start_clock(double) override { k = 0; }
};

/// sys from x(0) = 1 over [0, 2] s with a 0.1-s output grid (u_0 = −1).
RunResult run_from_one(Sampled& sys) {
  sys.u = -1.0;
  Integrator integ;
  IntegratorOptions o;
  o.t_end = 2.0;
  o.output_dt = 0.1;
  return integ.run(sys, {1.0}, 0, o);
}

}  // namespace

TEST_CASE("clock: a sampled loop is integrated exactly between its sample times", "[sim][clock]") {
  Sampled sys;
  const RunResult r = run_from_one(sys);  // u_0 = −x(0)
  REQUIRE(r.outcome == RunOutcome::finished);
  CHECK(r.stats.clock_ticks == 7);  // 0.25, …, 1.75 (2.0 is the horizon)
  CHECK(r.stats.clock_restarts == 7);
  CHECK(r.clock_final[0] == 7);
  // x(2) = x(1.75) + 0.25 u_7 = 0.75^8 (the last piece ends at the horizon).
  CHECK(r.x_final[0] == Approx(std::pow(0.75, 8)).epsilon(1e-12));
  const Trajectory& tr = r.traj;
  REQUIRE(tr.clock.size() == tr.rows());
  int pairs = 0;
  for (size_t i = 0; i < tr.rows(); ++i) {
    const double t = tr.t[i];
    const long k = tr.clock[i][0];
    // Every row holds the sample it was integrated with: k h ≤ t ≤ (k + 1) h.
    CHECK(static_cast<double>(k) * sys.h <= t);
    CHECK(t <= static_cast<double>(k + 1) * sys.h);
    // Exact between samples: x = 0.75^k (1 − (t − k h)).
    CHECK(tr.state(i)[0] == Approx(std::pow(0.75, k) * (1.0 - (t - static_cast<double>(k) * sys.h))).epsilon(1e-12));
    if (i > 0 && tr.t[i - 1] == t) {
      ++pairs;  // both sides of a clock time: the same x, the clock before and after
      CHECK(tr.state(i)[0] == tr.state(i - 1)[0]);
      CHECK(k == tr.clock[i - 1][0] + 1);
    }
  }
  CHECK(pairs == 7);
}

TEST_CASE("clock: a root that a clock time takes across zero is an event at that time", "[sim][clock]") {
  Sampled sys;
  sys.flip = true;
  sys.u = 1.0;
  Integrator integ;
  IntegratorOptions o;
  o.t_end = 1.1;
  const RunResult r = integ.run(sys, {0.0}, 0, o);
  REQUIRE(r.outcome == RunOutcome::finished);
  REQUIRE(r.events.size() == 4);  // u changes sign at 0.25, 0.5, 0.75, 1.0 and never between
  for (size_t i = 0; i < r.events.size(); ++i) {
    CHECK(r.events[i].t == static_cast<double>(i + 1) * 0.25);
    const EventData::Value* dir = r.events[i].data.find("direction");
    REQUIRE(dir != nullptr);
    CHECK(std::get<long long>(*dir) == (i % 2 == 0 ? -1 : 1));
  }
  CHECK(r.x_final[0] == Approx(0.1).margin(1e-12));  // up 0.25, down 0.25, …, then up 0.1
}

TEST_CASE("clock: a clock time that changes nothing writes no rows and costs no restart", "[sim][clock]") {
  Sampled sys;
  sys.idle = true;
  const RunResult r = run_from_one(sys);
  REQUIRE(r.outcome == RunOutcome::finished);
  CHECK(r.stats.clock_ticks == 7);
  CHECK(r.stats.clock_restarts == 0);
  CHECK(r.stats.restarts == 0);
  CHECK(r.traj.rows() == 21);  // the grid only
  CHECK(r.x_final[0] == Approx(-1.0).margin(1e-12));
}
