// Reading a certificate or series document for the report (internal to reports/): every
// accessor tolerates absent keys, wrong types and nulls (shown as "—", numbers as NaN).
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace vff::reports::doc {

using json = nlohmann::json;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr const char* kDash = "—";

inline const json& at(const json& j, const char* key) {
  static const json null_value;
  if (!j.is_object()) return null_value;
  const auto it = j.find(key);
  return it == j.end() ? null_value : *it;
}

inline double number(const json& j) { return j.is_number() ? j.get<double>() : kNaN; }

inline std::string fmt(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "inf" : "−inf";
  char buf[48];
  if (v == std::floor(v) && std::fabs(v) < 1e7)
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else
    std::snprintf(buf, sizeof buf, "%.4g", v);
  std::string s = buf;
  if (!s.empty() && s[0] == '-') s.replace(0, 1, "−");
  return s;
}

inline std::string dump(const json& j, int indent = -1) {
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

/// Any JSON value as table text: null/absent "—", numbers formatted, strings as they are.
inline std::string text(const json& j) {
  if (j.is_null()) return kDash;
  if (j.is_string()) return j.get<std::string>();
  if (j.is_boolean()) return j.get<bool>() ? "yes" : "no";
  if (j.is_number_integer()) {  // counts are shown exactly
    const std::string s = j.dump();
    return s[0] == '-' ? "−" + s.substr(1) : s;
  }
  if (j.is_number()) return fmt(j.get<double>());
  return dump(j);
}

inline std::string str(const json& j, const char* key) { return text(at(j, key)); }

inline const json& array(const json& j, const char* key) {
  static const json empty = json::array();
  const json& a = at(j, key);
  return a.is_array() ? a : empty;
}

/// Column `key` of the series with exactly n entries (absent, null or non-numeric -> NaN).
inline std::vector<double> column(const json& s, const char* key, std::size_t n) {
  std::vector<double> out(n, kNaN);
  const json& a = array(s, key);
  for (std::size_t i = 0; i < n && i < a.size(); ++i) out[i] = number(a[i]);
  return out;
}

/// Component k of the vector-valued column `key` (rows of numbers), n entries.
inline std::vector<double> component(const json& s, const char* key, std::size_t k, std::size_t n) {
  std::vector<double> out(n, kNaN);
  const json& a = array(s, key);
  for (std::size_t i = 0; i < n && i < a.size(); ++i)
    if (a[i].is_array() && k < a[i].size()) out[i] = number(a[i][k]);
  return out;
}

inline std::vector<double> absolute(std::vector<double> v) {
  for (double& x : v) x = std::fabs(x);
  return v;
}

}  // namespace vff::reports::doc
