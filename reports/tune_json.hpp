// tune.json (schema vff.tune/1): the tuning result, the certificates' comparison and the
// overlay series as JSON documents; the one place they are serialised.
#pragma once

#include <nlohmann/json.hpp>

#include "table.hpp"
#include "tune/tune.hpp"

namespace vff::reports {

/// The tuning result (Ipopt status, gains, evaluations before and after, history, c*,
/// gradient check); tune.json without its "scenario" and "certificates" members.
nlohmann::json tune_json(const TuneResult& r);
/// {before_pass, after_pass, passes_what_the_original_passes, checks: [{id, title, before, after}]}.
nlohmann::json certificate_comparison_json(const CertificateComparison& c);
/// Ipopt's iterations as a table (tune_history.csv / .mat / .h5): iter, restoration (1 in
/// the restoration phase), objective, inf_pr, and the free gains (components: their names),
/// with the attributes scenario (the original, JSON), status and vff_version.
DataFile tune_history_data(const TuneResult& r, const nlohmann::json& scenario);
/// {t, e_c, e_e, f_n, tau}: the series of the tune report's overlays.
nlohmann::json tune_series_json(const TuneSeries& s);

}  // namespace vff::reports
