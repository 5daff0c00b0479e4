#include "margins_json.hpp"

#include <cmath>

#include "json_number.hpp"
#include "margins_report.hpp"
#include "output.hpp"

namespace vff::reports {

namespace {
using json = nlohmann::json;
using namespace vff::margins;


json evaluation_json(const Evaluation& e) {
  json r = json::object();
  for (int k = 0; k < kResidualCount; ++k) r[name(static_cast<Residual>(k))] = finite_or_null(e.residual_integral[k]);
  return {{"value", finite_or_null(e.value)},
          {"pass", e.pass},
          {"label", e.label},
          {"reason", e.reason},
          {"metric", finite_or_null(e.metric)},
          {"scanned", e.scanned},
          {"steps", e.steps},
          {"t_final_s", finite_or_null(e.t_final)},
          {"nuKnu_integral", finite_or_null(e.nuKnu_integral)},
          {"residual_integrals", r},
          {"dominant_residual", e.dominant ? json(name(*e.dominant)) : json(nullptr)},
          {"growing_residual", e.growing ? json(name(*e.growing)) : json(nullptr)},
          {"growth", finite_or_null(e.growth)}};
}

json parameter_json(const ParameterMargin& p) {
  json ev = json::array();
  for (const Evaluation& e : p.evaluations) ev.push_back(evaluation_json(e));
  json again = json::array();
  for (double v : p.passes_again_at) again.push_back(finite_or_null(v));
  const Evaluation* f = p.failing();
  json failure = nullptr;
  if (f)
    failure = {{"value", finite_or_null(f->value)},
               {"label", f->label},
               {"reason", f->reason},
               {"dominant_residual", f->dominant ? json(name(*f->dominant)) : json(nullptr)},
               {"growing_residual", f->growing ? json(name(*f->growing)) : json(nullptr)},
               {"growth", finite_or_null(f->growth)}};
  return {{"name", p.info.name},
          {"unit", p.info.unit},
          {"description", p.info.description},
          {"derived", p.info.derived},
          {"nominal", finite_or_null(p.info.nominal)},
          {"from", finite_or_null(p.range.from)},
          {"to", finite_or_null(p.range.to)},
          {"spacing", name(p.range.spacing)},
          {"status", name(p.status)},
          {"margin", finite_or_null(p.margin)},
          {"first_failing", finite_or_null(p.first_failing)},
          {"bracket_width", p.margin && p.first_failing ? finite_or_null(std::abs(*p.first_failing - *p.margin)) : json(nullptr)},
          {"failure", failure},
          {"non_monotone", !p.passes_again_at.empty()},
          {"passes_again_at", again},
          {"evaluations", ev}};
}
}  // namespace

json margins_json(const MarginsResult& r) {
  json params = json::array();
  for (const ParameterMargin& p : r.parameters) params.push_back(parameter_json(p));
  json checks = json::array();
  for (CheckId id : r.options.checks) checks.push_back(name(id));
  const MarginOptions& o = r.options;
  return {{"schema", "vff.margins/1"},
          {"scenario", {{"name", r.scenario}, {"completed", r.echo}}},
          {"criterion", name(o.criterion)},
          {"tolerance", o.criterion == Criterion::converged ? finite_or_null(r.tol) : json(nullptr)},
          {"checks", checks},
          {"scan", o.scan},
          {"bisections", o.bisections},
          {"output_dt", finite_or_null(o.output_dt)},
          {"claim",
           "sampled: each margin is the last value that passed before the first failure found by a scan and "
           "bisection from the range's start; values between evaluated points were not checked (not a proof)"},
          {"all_start_pass", r.all_start_pass},
          {"evaluations", r.evaluations},
          {"parameters", params},
          {"timing", {{"wall_time_s", finite_or_null(r.wall_time_s)}, {"threads", r.threads}, {"ranks", r.ranks}}}};
}

void write_margins(const std::string& out_dir, const MarginsResult& r) {
  const json doc = margins_json(r);
  write_json(out_dir + "/margins.json", doc);
  write_margins_report(out_dir, doc);
}

}  // namespace vff::reports
