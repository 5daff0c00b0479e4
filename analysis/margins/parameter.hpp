// The parameters of `vff margins` (docs/MODEL.md §12): what one value of a robustness
// parameter changes in a scenario.
//
// A parameter is either a numeric key of the completed scenario (any dotted path whose value
// is one number: camera.latency, camera.rate, camera.pixel_noise, contact.restitution,
// controller.k_F, …) or one of the derived errors below, which edit several keys at once:
//
//   focal_error            ε [1]: the controller's focal lengths are (1 + ε) × the plant's
//                          (controller.model.intrinsics f_x, f_y, or controller.model.focal);
//                          its principal point stays the plant's
//   camera_angle_error     δ [rad]: the controller's camera orientation is R_wc Rx(δ), the
//                          plant's turned about the camera's own x axis (a tilt of the optical axis)
//   camera_position_error  δ [m]: the controller's camera position is p_wc + δ R_wc e_x, the
//                          plant's moved along the camera's own x axis
//   target_speed           v [m/s]: target.motion.velocity scaled so that its linear part has
//                          norm v (needs target.motion.kind twist with a non-zero linear part)
//   mass_error             ε [1]: the controller's link masses are (1 + ε) × the plant's
//                          (controller.model.masses of a planar arm, controller.model.mass_scale
//                          of a chain or URDF arm, which scales the inertias too)
//
// A value is applied to the scenario's echo and the echo is loaded again, so that every
// value is checked like the key in a file (its bounds, its interplay with other keys) and
// every derived quantity is rebuilt; a value the loader refuses is a ScenarioError.
#pragma once

#include <string>
#include <vector>

#include "common/study.hpp"

namespace vff::margins {

/// How the values between a range's ends are spaced: linear, or geometric (both ends > 0).
enum class Spacing { linear, log };
/// "linear" or "log".
const char* name(Spacing s);

/// A parameter with its search range: from `from` (expected to pass: the nominal end) towards
/// `to` (the degraded end); `to` may be below `from` (a frame rate degrades downwards).
struct ParameterRange {
  std::string name;
  double from = 0, to = 1;
  Spacing spacing = Spacing::linear;
  /// The value a fraction s ∈ [0, 1] of the way from `from` to `to` (exactly `to` at s = 1).
  double at(double s) const;
};

/// One parameter as `vff margins` knows it.
struct ParameterInfo {
  std::string name;
  std::string unit;         ///< "s", "Hz", "px", "1", …; "" for a key without a listed unit
  std::string description;  ///< one line
  bool derived = false;     ///< one of the derived errors (not a key of the scenario)
  double nominal = 0;       ///< the scenario's value (0 for a derived error)
  ParameterRange range;     ///< the default search range
};

/// The derived errors' names and the keys with a listed unit and default range, in the order
/// above (for --help and messages).
std::vector<std::string> listed_parameters();

/// The parameter `name` of the scenario `st`: a derived error or a numeric key of its echo.
/// \throws ScenarioError (one line naming the parameter and what is wrong): an unknown name,
///   a key whose value is not one number, a derived error the scenario cannot have
///   (target_speed on a target without a linear twist).
ParameterInfo parameter_info(const Study& st, const std::string& name);
ParameterInfo parameter_info(const Model& m, const std::string& name);

/// Reads FROM:TO or FROM:TO:log|linear (numbers as in scenario files, pi forms too).
/// \throws std::invalid_argument with one line naming the spec.
ParameterRange parse_range(const std::string& name, const std::string& spec);

/// The scenario `st` with parameter `name` set to `value` (parameter_info's rules).
/// \throws ScenarioError naming `source` + the parameter and value if the loader refuses it.
Study apply_parameter(const Study& st, const std::string& name, double value);
/// The same on a Model (its echo holds the analyses' sections too); the Model's own
/// simulation.output_dt and max_steps (a sweep sets them on the Model) are kept unless the
/// parameter is that key.
Model apply_parameter(const Model& m, const std::string& name, double value);
/// The echo of `m` with the parameter set (what apply_parameter loads).
nlohmann::json parameter_echo(const Model& m, const std::string& name, double value);

}  // namespace vff::margins
