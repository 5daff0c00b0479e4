// tune.json (schema vff.tune/1): the tuning result, the certificates' comparison and the
// overlay series as JSON documents; the one place they are serialised.
#pragma once

#include <nlohmann/json.hpp>

#include "tune/tune.hpp"

namespace vff::reports {

/// The tuning result (Ipopt status, gains, evaluations before and after, history, c*,
/// gradient check); tune.json without its "scenario" and "certificates" members.
nlohmann::json tune_json(const TuneResult& r);
/// {before_pass, after_pass, passes_what_the_original_passes, checks: [{id, title, before, after}]}.
nlohmann::json certificate_comparison_json(const CertificateComparison& c);
/// {t, e_c, e_e, f_n, tau}: the series of the tune report's overlays.
nlohmann::json tune_series_json(const TuneSeries& s);

}  // namespace vff::reports
