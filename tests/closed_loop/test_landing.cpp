// Impacts with restitution (MODEL.md §5): the bounces shrink geometrically to a Zeno point; a
// rebound slower than contact.landing_speed lands, so the contact phase begins. Without the rule
// (landing_speed 0) the paper's scenario passes through the wall.
#include <catch2/catch.hpp>

#include "closed_loop/simulate.hpp"
#include "common/study.hpp"

using namespace vff;

namespace {
Model with_contact(const std::string& restitution, const std::string& landing) {
  const Study st = load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml");
  nlohmann::json e = st.model.echo;
  apply_override(e, "contact.restitution", restitution);
  apply_override(e, "contact.landing_speed", landing);
  apply_override(e, "simulation.output_dt", "0.01");
  return reload_study(e, "paper_fig4 with restitution " + restitution).model;
}
}  // namespace

TEST_CASE("landing: bounces of e_r = 0.3 end in a landing and the contact phase", "[landing]") {
  const Model m = with_contact("0.3", "1e-3");
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  REQUIRE(!r.failed());
  std::vector<double> applied, v_after;
  for (const Event& e : r.run.events) {
    CHECK(e.kind != EventKind::separation);
    if (e.kind != EventKind::impact) continue;
    applied.push_back(*e.data.number("restitution"));
  }
  REQUIRE(applied.size() >= 2);  // it bounced before it landed
  for (size_t i = 0; i + 1 < applied.size(); ++i) CHECK(applied[i] == 0.3);
  CHECK(applied.back() == 0);  // the landing
  CHECK(r.final.mode == Mode::contact);
  CHECK(std::abs(r.final.lambda - m.ctrl.lambda_d) < 1e-3);
}

TEST_CASE("landing: without the landing rule the bounces pass through the wall", "[landing]") {
  const Model m = with_contact("0.3", "0");
  Integrator integ;
  const SimulationResult r = simulate(m, integ, false);
  const bool in_contact_at_T = !r.failed() && r.final.mode == Mode::contact;
  CHECK(!in_contact_at_T);
}
