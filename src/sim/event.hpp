// The labelled events of a run (MODEL.md §7): what happened, when, and the numbers that go
// with it. Every kind vff reports is an EventKind with one name (event.cpp's table), the name
// that outputs and samples.csv labels carry.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace vff {

enum class EventKind {
  // mode changes and jumps of the closed loops (MODEL.md §6)
  impact,                        ///< rigid contact: the impulse (§6.2) and its mode after
  contact,                       ///< compliant contact: the hand enters the wall
  separation,                    ///< the hand leaves the wall (λ falls through 0)
  small_angle_domain_left,       ///< |ê_R| rises through 1: (11)'s domain left (§9)
  small_angle_domain_reentered,  ///< |ê_R| falls through 1
  // the arm's limits (robot.joint_limits: report; terminal under stop)
  joint_position_limit,  ///< a joint angle crosses its lower or upper limit (out or back in)
  joint_velocity_limit,  ///< |q̇_i| crosses the joint's velocity limit (above or back below)
  torque_saturation,     ///< robot.torque_limits: saturate: |τ_i| of the law reaches its effort limit (on or off)
  // terminal conditions of the closed loops
  kinematic_singularity,  ///< σ_min(J_b) below robot.singularity_tol
  feature_behind_camera,  ///< a true or estimated feature's depth below camera.z_min
  feature_out_of_image,   ///< a true feature leaves camera.image_size (the camera loses it)
  estimate_diverged,      ///< the estimate left the range the features allow
  // a right-hand side that cannot be evaluated
  rhs_failure,                   ///< a system without a label of its own
  contact_solve_singular,        ///< the rigid contact's λ solve is singular
  small_angle_rebuild_singular,  ///< q̈_r unbounded at |ê_R| = 1
  image_jacobian_rank_drop,      ///< the image Jacobian at the estimate lost rank
  non_finite_state,              ///< a state or an acceleration that is not finite
  // the integrator's own
  too_many_steps,       ///< more steps than max_steps
  integration_stalled,  ///< time advances no more (steps shrinking at a singularity)
  integrator_failure,   ///< CVODES returned an error flag (its name in data "flag")
  zeno,                 ///< more events than max_events
};

/// A run may have at most this many marks per allowed event (max_events) before it is Zeno.
inline constexpr int kMarksPerEvent = 10;

/// A mark: an event that changes neither the state nor the mode (the small-angle domain left
/// or re-entered, a joint limit crossed, a joint's torque saturating or released). V cannot jump there, and the Zeno bound
/// (max_events) counts it apart, up to kMarksPerEvent · max_events.
inline bool is_mark(EventKind k) {
  return k == EventKind::small_angle_domain_left || k == EventKind::small_angle_domain_reentered ||
         k == EventKind::joint_position_limit || k == EventKind::joint_velocity_limit ||
         k == EventKind::torque_saturation;
}

/// The name of a kind as outputs write it ("impact", "integration_stalled", …).
const char* event_name(EventKind k);
/// The kind of a name; nullopt for a name vff does not use.
std::optional<EventKind> event_kind(std::string_view name);

/// Kind-specific numbers of an event (impulse, σ_min, …), by key in ascending order.
class EventData {
 public:
  using Value = std::variant<long long, double, std::string, std::vector<double>>;
  using Entry = std::pair<std::string, Value>;

  void set(std::string_view key, double v) { put(key, Value(v)); }
  void set(std::string_view key, long long v) { put(key, Value(v)); }
  void set(std::string_view key, long v) { put(key, Value(static_cast<long long>(v))); }
  void set(std::string_view key, int v) { put(key, Value(static_cast<long long>(v))); }
  void set(std::string_view key, std::string v) { put(key, Value(std::move(v))); }
  void set(std::string_view key, const char* v) { put(key, Value(std::string(v))); }
  void set(std::string_view key, std::vector<double> v) { put(key, Value(std::move(v))); }

  /// The value of `key`, nullptr if absent.
  const Value* find(std::string_view key) const;
  /// A number (integer or real) at `key`; nullopt if absent or not a number.
  std::optional<double> number(std::string_view key) const;
  bool empty() const { return entries_.empty(); }
  std::size_t size() const { return entries_.size(); }
  std::vector<Entry>::const_iterator begin() const { return entries_.begin(); }
  std::vector<Entry>::const_iterator end() const { return entries_.end(); }

 private:
  void put(std::string_view key, Value v);
  std::vector<Entry> entries_;  ///< sorted by key, keys unique
};

/// A labelled event of a run: a mode change, a jump, or a numerical failure.
struct Event {
  double t = 0;
  EventKind kind = EventKind::rhs_failure;
  bool terminal = false;  ///< the run stopped here
  int mode_before = 0, mode_after = 0;
  EventData data;
  const char* name() const { return event_name(kind); }
};

/// "t = 0.11324 s, sigma_min = 0.00099, tol = 0.001": the time and the data of an event in
/// one line (numbers as %.6g, strings as they are, vectors as [a,b,…]).
std::string event_reason(const Event& e);

}  // namespace vff
