// A computed number as JSON: the number, or null where there is none (NaN, ±inf, or an
// absent optional), so that no sentinel reaches a document (internal to reports/).
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <optional>

namespace vff::reports {

inline nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
inline nlohmann::json finite_or_null(const std::optional<double>& v) {
  return v ? finite_or_null(*v) : nlohmann::json(nullptr);
}

}  // namespace vff::reports
