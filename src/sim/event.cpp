// The one name table of the event kinds (event.hpp) and the event data's map.
#include "sim/event.hpp"

#include <algorithm>
#include <array>
#include <cstdio>

namespace vff {
namespace {

struct KindName {
  EventKind kind;
  const char* name;
};

// In the enum's order (event_name indexes it; a test checks the order and the round trip).
constexpr std::array<KindName, 21> kNames{{
    {EventKind::impact, "impact"},
    {EventKind::contact, "contact"},
    {EventKind::separation, "separation"},
    {EventKind::small_angle_domain_left, "small_angle_domain_left"},
    {EventKind::small_angle_domain_reentered, "small_angle_domain_reentered"},
    {EventKind::joint_position_limit, "joint_position_limit"},
    {EventKind::joint_velocity_limit, "joint_velocity_limit"},
    {EventKind::torque_saturation, "torque_saturation"},
    {EventKind::kinematic_singularity, "kinematic_singularity"},
    {EventKind::feature_behind_camera, "feature_behind_camera"},
    {EventKind::feature_out_of_image, "feature_out_of_image"},
    {EventKind::estimate_diverged, "estimate_diverged"},
    {EventKind::rhs_failure, "rhs_failure"},
    {EventKind::contact_solve_singular, "contact_solve_singular"},
    {EventKind::small_angle_rebuild_singular, "small_angle_rebuild_singular"},
    {EventKind::image_jacobian_rank_drop, "image_jacobian_rank_drop"},
    {EventKind::non_finite_state, "non_finite_state"},
    {EventKind::too_many_steps, "too_many_steps"},
    {EventKind::integration_stalled, "integration_stalled"},
    {EventKind::integrator_failure, "integrator_failure"},
    {EventKind::zeno, "zeno"},
}};
static_assert(static_cast<std::size_t>(EventKind::zeno) + 1 == kNames.size(), "one name per EventKind");

bool key_less(const EventData::Entry& e, std::string_view key) { return e.first < key; }

}  // namespace

const char* event_name(EventKind k) { return kNames[static_cast<std::size_t>(k)].name; }

std::optional<EventKind> event_kind(std::string_view name) {
  for (const KindName& kn : kNames)
    if (name == kn.name) return kn.kind;
  return std::nullopt;
}

void EventData::put(std::string_view key, Value v) {
  auto it = std::lower_bound(entries_.begin(), entries_.end(), key, key_less);
  if (it != entries_.end() && it->first == key)
    it->second = std::move(v);
  else
    entries_.insert(it, Entry(std::string(key), std::move(v)));
}

const EventData::Value* EventData::find(std::string_view key) const {
  auto it = std::lower_bound(entries_.begin(), entries_.end(), key, key_less);
  return it != entries_.end() && it->first == key ? &it->second : nullptr;
}

std::optional<double> EventData::number(std::string_view key) const {
  const Value* v = find(key);
  if (!v) return std::nullopt;
  if (const double* d = std::get_if<double>(v)) return *d;
  if (const long long* i = std::get_if<long long>(v)) return static_cast<double>(*i);
  return std::nullopt;
}

namespace {
/// A value of an event's data as event_reason writes it.
std::string data_text(const EventData::Value& v) {
  char buf[32];
  if (const double* d = std::get_if<double>(&v)) {
    std::snprintf(buf, sizeof buf, "%.6g", *d);
    return buf;
  }
  if (const long long* i = std::get_if<long long>(&v)) {
    std::snprintf(buf, sizeof buf, "%.6g", static_cast<double>(*i));
    return buf;
  }
  if (const std::string* str = std::get_if<std::string>(&v)) return *str;
  std::string s = "[";
  for (double x : std::get<std::vector<double>>(v)) {
    std::snprintf(buf, sizeof buf, "%.6g", x);
    if (s.size() > 1) s += ',';
    s += buf;
  }
  return s + "]";
}
}  // namespace

std::string event_reason(const Event& e) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "t = %.6g s", e.t);
  std::string s = buf;
  for (const auto& [k, v] : e.data) s += ", " + k + " = " + data_text(v);
  return s;
}

}  // namespace vff
