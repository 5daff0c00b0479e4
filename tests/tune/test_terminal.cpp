// The terminal rows of the tuning problem (MODEL.md §10): each error component at T within
// ±terminal_error, as ±asinh(u_i/r) − asinh(1) ≤ 0 (TunedLoop::terminal_bound).
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

#include "common/study.hpp"
#include "closed_loop/simulate.hpp"
#include "tune/tune.hpp"

using namespace vff;

TEST_CASE("terminal rows: ±asinh(e_i/r) − asinh(1) of each error component at T, zero exactly at |e_i| = r", "[tune]") {
  // The components from the §8 diagnostics of a plain run (true errors, λ), the rows from
  // TunedLoop: a wrong sign, offset, scale or component moves a row away from the formula
  // and the largest one's zero off max |e_i| = r.
  Study st = load_study(VFF_SOURCE_DIR "/models/paper_fig4.yaml");
  Model m = st.model;
  m.sim.t_end = 0.35;  // in contact after the impact, errors not yet small
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  REQUIRE(!r.failed());
  const Diagnostics& f = r.final;
  std::vector<double> u(f.e_c.data(), f.e_c.data() + 6);
  u.insert(u.end(), f.e_e.data(), f.e_e.data() + 6);
  u.push_back((f.lambda - m.ctrl.lambda_d) / m.ctrl.lambda_d);
  REQUIRE(u.size() == static_cast<size_t>(TunedLoop::kTerminalComponents));
  double u_max = 0;
  for (double v : u) u_max = std::max(u_max, std::abs(v));
  REQUIRE(u_max > 0);
  std::vector<double> xT = r.run.x_final;
  xT.resize(xT.size() + TunedLoop::kExtra, 0.0);
  const double a1 = std::asinh(1.0);
  for (const double scale : {0.5, 1.0, 2.0}) {
    TuningSpec spec = st.tuning;
    spec.terminal_error = scale * u_max;
    TunedLoop sys(m, spec, {});
    std::vector<double> g;
    REQUIRE(sys.terminal_bound(r.run.t_final, xT.data(), r.run.mode_final, nullptr, g, nullptr));
    REQUIRE(g.size() == static_cast<size_t>(TunedLoop::kTerminalRows));
    CAPTURE(scale, u_max);
    for (int i = 0; i < TunedLoop::kTerminalComponents; ++i) {
      const double s = std::asinh(u[i] / spec.terminal_error);
      CAPTURE(i, u[i], g[2 * i], g[2 * i + 1]);
      CHECK(std::abs(g[2 * i] - (s - a1)) <= 1e-9);
      CHECK(std::abs(g[2 * i + 1] - (-s - a1)) <= 1e-9);
    }
    const double g_max = *std::max_element(g.begin(), g.end());
    if (scale == 1.0) CHECK(std::abs(g_max) <= 1e-9);
    if (scale == 0.5) CHECK(g_max > 0.5);   // |e_i| = 2r: asinh(2) − asinh(1) = 0.56
    if (scale == 2.0) CHECK(g_max < -0.39);  // |e_i| = r/2: asinh(1/2) − asinh(1) = −0.40
  }
}
