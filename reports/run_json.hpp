// The JSON of a run's events and integrator counters, as summary.json and certificate.json
// write them.
#pragma once

#include <nlohmann/json.hpp>

#include "sim/hybrid.hpp"

namespace vff {

/// {"key": value, …} in ascending key order; integers stay integers.
nlohmann::json event_data_json(const EventData& d);
/// {"t", "kind", "terminal", "mode_before", "mode_after", "data"}.
nlohmann::json event_json(const Event& e);
/// The integrator's counters (steps, right-hand sides, Jacobians, …, wall_time_s).
nlohmann::json stats_json(const IntegratorStats& s);

}  // namespace vff
