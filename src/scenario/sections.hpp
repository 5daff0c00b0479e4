// The scenario loader's section readers: one per top-level section of a scenario file
// (models/README.md "Schema"), each returning the struct it fills and its part of the echo.
// Internal to the loader (src/scenario) and to the readers of the analyses' sections
// (analysis/common/study.hpp), which use the `paper` constants; build() (scenario.cpp)
// calls them in one fixed order, so that the first error of a file is always the same one.
//
// Defaults: a key that is absent takes the in-class value of the struct it fills (GainsT,
// ContactParams, SimOptions, …: those values are the paper scenario of MODEL.md §11). Where
// the struct's in-class value is neutral (an identity pose, an empty list, a chain without
// joints), the paper's value is one of the named constants of `paper` below.
#pragma once

#include <numbers>
#include <string>
#include <vector>

#include "scenario/reader.hpp"

namespace vff::scenario {

/// The paper scenario's geometry (MODEL.md §11) where the structs' in-class values are neutral.
namespace paper {
inline const std::vector<double> kLengths{0.2, 0.2, 0.1};  ///< robot.lengths [m]
inline const std::vector<double> kMasses{1.0, 1.0, 0.5};   ///< robot.masses [kg]
inline const Vec3d kP_wc{0.47, 0.05, 1.0};                  ///< camera.p_wc [m]
/// camera.xi_theta_wc: Rx(π), so that the +z optical axis looks down at the target
inline const Vec3d kXi_wc{std::numbers::pi, 0, 0};
inline const Vec3d kP_wo{0.47, 0.05, 0.0};                  ///< target.p_wo [m]
inline const std::vector<Vec3d> kFeatures{Vec3d(0.03, 0.03, 0), Vec3d(-0.03, 0.03, 0), Vec3d(-0.03, -0.03, 0),
                                          Vec3d(0.03, -0.03, 0)};  ///< target.features [m]
inline const Vec3d kP_d{0.03, 0, 0};                        ///< controller.p_d [m]
inline const Vec3d kP_ee{0.53, -0.95, 0};                   ///< initial.p_ee [m] (Fig. 6's caption)
inline const Vec3d kXi_ee{0, 0, std::numbers::pi / 4};      ///< initial.xi_theta_ee [rad]
/// initial.q [rad], for the 3-joint arm only
inline const std::vector<double> kQ0{-std::numbers::pi / 2, std::numbers::pi / 2, std::numbers::pi / 2};
}  // namespace paper

/// A section's struct and the section as the echo writes it (input schema, defaults filled in).
template <class T> struct Read {
  T value;
  json echo;
};

/// robot (MODEL.md §3): the plant's chain; `arm` keeps the links as written for the
/// controller's copy, `planar` is robot.kind.
struct RobotRead {
  Chain chain;
  ArmSpec arm;
  std::string kind;
  bool planar = true;
  json echo;
  std::vector<std::string> warnings;     ///< robot.kind urdf: what load_urdf warned of
  std::string base_link, tip_link;       ///< robot.kind urdf: the chain's ends …
  Pose<double> tool;                     ///< … and the hand frame in tip_link's (controller.model.urdf reads the same)
};
RobotRead read_robot(const Reader& r, const Section& top);

/// camera (§4).
Read<Camera> read_camera(const Reader& r, const Section& top);
/// A camera's projection from section s (camera, or controller.model): `focal` (λ_f) or
/// `intrinsics` [f_x, f_y, c_x, c_y] (pixels), not both, and with intrinsics an optional
/// `image_size` [width, height] (only if with_size). Keys absent keep cam's values; the
/// keys read are echoed into e.
void read_projection(const Reader& r, const Section& s, bool with_size, Camera& cam, json& e);

/// target (§4).
Read<Target> read_target(const Reader& r, const Section& top);

/// contact (§5): the surface and the contact model.
struct ContactRead {
  Surface surface;
  ContactParams contact;
  json echo;
};
ContactRead read_contact(const Reader& r, const Section& top);

/// controller (§6) and its own copy of the model (controller.model, plant values by default).
/// The echo's lambda_d is final only after resolve_goal (when f_n_d is given).
struct ControllerRead {
  ControllerParams ctrl;
  bool same_robot = true;       ///< ctrl.robot equals the plant's chain
  bool force_in_newton = false; ///< f_n_d was given: lambda_d = f_n_d |∇φ(q_goal)|
  double f_n_d = 0;             ///< [N]
  Vec3d p_d = Vec3d::Zero();    ///< as written, for the goal's messages [m]
  json echo;
};
ControllerRead read_controller(const Reader& r, const Section& top, const RobotRead& robot, const Camera& camera,
                               const Target& target, const Surface& surface);

/// simulation (§7).
Read<SimOptions> read_simulation(const Reader& r, const Section& top);

/// excitation (§8 check 4), its sinusoids drawn for an n-joint arm.
Read<Excitation> read_excitation(const Reader& r, const Section& top, int n);

/// initial (§7) for an n-joint arm and the loop `model_a` (A) or B: only that loop's
/// velocity key (s or qd) is allowed.
Read<InitialState> read_initial(const Reader& r, const Section& top, int n, bool model_a);

}  // namespace vff::scenario
