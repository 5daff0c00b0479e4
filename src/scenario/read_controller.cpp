// Reader of the controller section and of the controller's own copy of the model
// (sections.hpp).
#include "robot/urdf.hpp"
#include "scenario/sections.hpp"

namespace vff::scenario {
namespace {

constexpr long kMaxRateFrames = 50;  ///< controller.image_rate_frames

/// controller.fault names, in the order of enum Fault.
const std::vector<std::string> kFaults{"none", "drop_wrench_term", "flip_u_e", "non_christoffel_coriolis"};

/// The two chains are the same arm (a fast path of the closed loop, Model::same_robot).
bool same_chain(const Chain& a, const Chain& b) {
  bool same = a.dof() == b.dof() && a.base.p == b.base.p && a.base.R == b.base.R && a.tip == b.tip && a.tip_R == b.tip_R &&
              a.gravity == b.gravity && a.singularity_tol == b.singularity_tol;
  for (int i = 0; same && i < a.dof(); ++i) {
    const Joint &ja = a.joints[i], &jb = b.joints[i];
    same = ja.axis == jb.axis && ja.offset == jb.offset && ja.mass == jb.mass && ja.com == jb.com &&
           ja.inertia == jb.inertia;
  }
  return same;
}

/// controller.model: the plant's values in `ctrl`, overridden key by key; returns the echo of
/// the keys given.
json read_controller_model(const Reader& r, const Section& gs, const RobotRead& robot, const Camera& camera,
                           const Target& target, ControllerParams& ctrl) {
  const bool planar = robot.planar;
  const int n = robot.chain.dof();
  const std::vector<std::string> cam_keys{"p_wc", "xi_theta_wc", "quat_wc", "focal", "intrinsics", "features"};
  std::vector<std::string> cm_keys = cam_keys, cm_other;
  if (planar) {
    cm_keys.insert(cm_keys.end(), {"lengths", "masses"});
    cm_other = {"joints", "tip"};
  } else {
    cm_keys.insert(cm_keys.end(), {"joints", "tip", "mass_scale"});
    cm_other = {"lengths", "masses"};
    (robot.kind == "urdf" ? cm_keys : cm_other).push_back("urdf");
  }
  const Section ms = r.child(gs, "model", cm_keys, cm_other, "unknown key for robot.kind " + robot.kind);
  json e = json::object();
  ArmSpec carm = robot.arm;
  if (planar && (ms.has("lengths") || ms.has("masses"))) {
    r.planar_links(ms, carm, n, robot.arm.masses);
    ctrl.robot = planar_arm(carm.lengths, carm.masses);
    ctrl.robot.base = robot.chain.base;
    ctrl.robot.gravity = robot.chain.gravity;
    ctrl.robot.singularity_tol = robot.chain.singularity_tol;
    if (ms.has("lengths")) e["lengths"] = jvec(carm.lengths);
    if (ms.has("masses")) e["masses"] = jvec(carm.masses);
  }
  if (!planar) {
    // Another URDF of the same arm (an identified model against the nominal one): the same
    // base_link, tip_link and tool, so the same joints; its kinematics and inertials are the
    // controller's. `joints`, `tip` and `mass_scale` then apply on top of it.
    if (ms.has("urdf")) {
      const std::string file = r.resolve(r.text(ms, "urdf", ""));
      UrdfArm ua;
      try {
        ua = load_urdf(file, robot.base_link, robot.tip_link, robot.tool);
      } catch (const std::invalid_argument& ex) {
        r.fail(ms.at("urdf"), ex.what());
      }
      if (ua.chain.dof() != n)
        r.fail(ms.at("urdf"), "the controller's arm from " + robot.base_link + " to " + robot.tip_link +
                                  " must have the plant's " + std::to_string(n) + " joints, got " +
                                  std::to_string(ua.chain.dof()));
      ctrl.robot.joints = ua.chain.joints;
      ctrl.robot.tip = ua.chain.tip;
      ctrl.robot.tip_R = ua.chain.tip_R;
      e["urdf"] = file;
    }
    if (const auto nj = ms.get("joints")) {
      ctrl.robot.joints = r.joints(*nj, ms.at("joints"), n);
      e["joints"] = jjoints(ctrl.robot.joints);
    }
    if (ms.has("tip")) {
      ctrl.robot.tip = r.vec3(ms, "tip", robot.chain.tip);
      e["tip"] = jvec(ctrl.robot.tip);
    }
    // A link the controller believes heavier or lighter as a whole: its mass and its inertia
    // about the centre of mass scaled alike, the centre of mass where it is (an identified
    // model's typical error); applied after `joints`.
    if (ms.has("mass_scale")) {
      VecNd scale = VecNd::Ones(n);
      r.gain(ms, "mass_scale", n, scale);
      for (int i = 0; i < n; ++i) {
        ctrl.robot.joints[static_cast<size_t>(i)].mass *= scale(i);
        ctrl.robot.joints[static_cast<size_t>(i)].inertia *= scale(i);
      }
      e["mass_scale"] = jvec(scale);
    }
  }
  if (ms.has("p_wc")) {
    ctrl.camera.g_wc.p = r.vec3(ms, "p_wc", camera.g_wc.p);
    e["p_wc"] = jvec(ctrl.camera.g_wc.p);
  }
  if (ms.has("xi_theta_wc") || ms.has("quat_wc")) {
    const Rotation rot = r.rotation(ms, "xi_theta_wc", "quat_wc", Vec3d::Zero());
    ctrl.camera.g_wc.R = rot.R();
    rot.echo(e, "xi_theta_wc", "quat_wc");
  }
  read_projection(r, ms, false, ctrl.camera, e);  // calibration error in f_x, f_y, c_x, c_y
  if (const auto nf = ms.get("features")) {
    ctrl.features = r.features(*nf, ms.at("features"), static_cast<int>(target.features.size()));
    json fs = json::array();
    for (const auto& p : ctrl.features) fs.push_back(jvec(p));
    e["features"] = fs;
  }
  return e;
}

}  // namespace

ControllerRead read_controller(const Reader& r, const Section& top, const RobotRead& robot, const Camera& camera,
                               const Target& target, const Surface& surface) {
  const Section gs = r.child(top, "controller", {"K_s", "k_F", "alpha", "K_c", "K_e", "lambda_d", "f_n_d", "p_d",
                                                 "xi_theta_d", "quat_d", "project_in_free_flight", "image_prediction", "image_rate_frames", "model", "fault"});
  const int n = robot.chain.dof();
  ControllerRead out;
  ControllerParams& ctrl = out.ctrl;
  const ControllerParams def;
  Gains& gains = ctrl.gains;  // holds the in-class defaults
  gains.K_s.setConstant(n, Gains::kK_s_entry);
  r.gain(gs, "K_s", n, gains.K_s);
  gains.k_F = r.scalar_up_to(gs, "k_F", def.gains.k_F, kMaxGain);
  gains.alpha = r.scalar_up_to(gs, "alpha", def.gains.alpha, kMaxGain);
  r.gain(gs, "K_c", 6, gains.K_c);
  r.gain(gs, "K_e", 6, gains.K_e);
  if (gs.has("lambda_d") && gs.has("f_n_d"))
    r.fail(gs.at("f_n_d"), "give either lambda_d or f_n_d, not both, got " + show(*gs.get("f_n_d")));
  out.force_in_newton = gs.has("f_n_d");
  ctrl.lambda_d = r.scalar(gs, "lambda_d", def.lambda_d, Rule::nonneg);
  out.f_n_d = r.scalar(gs, "f_n_d", 0.0, Rule::nonneg);
  out.p_d = r.vec3(gs, "p_d", paper::kP_d);
  const Rotation rot_d = r.rotation(gs, "xi_theta_d", "quat_d", Vec3d::Zero());
  ctrl.g_d = Reader::pose_from(out.p_d, rot_d);
  ctrl.project_in_free_flight = r.boolean(gs, "project_in_free_flight", def.project_in_free_flight);
  const std::string prediction = r.choice(gs, "image_prediction", "hold", {"hold", "extrapolate"});
  ctrl.image_prediction =
      prediction == "extrapolate" ? ControllerParams::ImagePrediction::extrapolate : ControllerParams::ImagePrediction::hold;
  ctrl.image_rate_frames = static_cast<int>(r.integer(gs, "image_rate_frames", def.image_rate_frames, 2, kMaxRateFrames));
  const std::string fault = r.choice(gs, "fault", kFaults[static_cast<int>(def.fault)], kFaults);
  ctrl.fault = static_cast<Fault>(std::find(kFaults.begin(), kFaults.end(), fault) - kFaults.begin());

  // the controller's own copy of the model: the plant's, overridden key by key
  ctrl.robot = robot.chain;
  ctrl.camera = camera;
  ctrl.features = target.features;
  ctrl.surface = surface;
  const bool has_ctrl_model = gs.has("model");
  const json ctrl_model_echo = read_controller_model(r, gs, robot, camera, target, ctrl);
  out.same_robot = same_chain(robot.chain, ctrl.robot);

  json& jg = out.echo;
  jg["K_s"] = jvec(gains.K_s);
  jg["k_F"] = gains.k_F;
  jg["alpha"] = gains.alpha;
  jg["K_c"] = jvec(gains.K_c);
  jg["K_e"] = jvec(gains.K_e);
  jg["lambda_d"] = ctrl.lambda_d;
  jg["p_d"] = jvec(out.p_d);
  rot_d.echo(jg, "xi_theta_d", "quat_d");
  jg["project_in_free_flight"] = ctrl.project_in_free_flight;
  jg["image_prediction"] = prediction;
  jg["image_rate_frames"] = ctrl.image_rate_frames;
  jg["fault"] = fault;
  if (has_ctrl_model) jg["model"] = ctrl_model_echo;
  return out;
}

}  // namespace vff::scenario
