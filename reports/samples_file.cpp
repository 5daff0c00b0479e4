#include "samples_file.hpp"

#include <limits>
#include <set>

namespace vff::reports {

Table samples_table(const roa::SweepSummary& s) {
  Table t;
  auto& index = t.add_scalar("index", "1", "the sample's index on the grid (row-major, last axis fastest)", "index");
  index.integer = true;
  std::vector<ColumnGroup*> axes;
  for (const roa::Axis& a : s.axes)
    axes.push_back(&t.add_scalar(a.name, "scenario units", "grid axis " + a.spec(), a.name));
  auto& label = t.add_scalar("label", "", "MODEL.md section 9 label (converged, ..., failed:<reason>)", "label");
  label.text = true;
  auto& reason = t.add_scalar("reason", "", "why not converged, or the failure's detail", "reason");
  reason.text = true;
  auto& tc = t.add_scalar("t_converge_s", "s", "first time within the convergence tolerance", "t_converge_s");
  auto& V0 = t.add_scalar("V0", "1", "V at t = 0", "V0");
  auto& E0 = t.add_scalar("E_ee0", "1", "E(g_ee(0)), the estimator level", "E_ee0");
  auto& eR = t.add_scalar("max_eR", "1", "max over the run of |e_R| of the estimate", "max_eR");
  auto& events = t.add_scalar("events", "1", "events of the run", "events");
  events.integer = true;
  std::set<std::string> extra_names;
  for (const roa::Sample& x : s.samples)
    for (const auto& [k, _] : x.result.extra) extra_names.insert(k);
  std::vector<std::pair<std::string, ColumnGroup*>> extras;
  for (const std::string& k : extra_names) extras.emplace_back(k, &t.add_scalar(k, "", "extra column", k));
  for (const roa::Sample& x : s.samples) {
    index.values.push_back(static_cast<double>(x.index));
    for (std::size_t k = 0; k < axes.size(); ++k) axes[k]->values.push_back(x.x[k]);
    label.strings.push_back(x.result.label);
    reason.strings.push_back(x.result.reason);
    tc.values.push_back(x.result.t_converge);
    V0.values.push_back(x.result.V0);
    E0.values.push_back(x.result.E_ee0);
    eR.values.push_back(x.result.max_eR);
    events.values.push_back(x.result.events);
    for (auto& [k, g] : extras) {
      const auto it = x.result.extra.find(k);
      g->values.push_back(it == x.result.extra.end() ? std::numeric_limits<double>::quiet_NaN() : it->second);
    }
  }
  t.rows = s.samples.size();
  t.check();
  return t;
}

DataFile samples_data(const roa::SweepSummary& s, const nlohmann::json& roa_doc) {
  DataFile f;
  f.data = samples_table(s);
  f.attributes = {{"scenario", s.scenario},
                  {"source", s.source},
                  {"vff_version", VFF_VERSION},
                  {"roa", roa_doc.dump(-1, ' ', true)}};
  return f;
}

}  // namespace vff::reports
