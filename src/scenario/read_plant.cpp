// Readers of the plant's sections: robot, camera, target, contact (sections.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <map>

#include "robot/urdf.hpp"
#include "scenario/format.hpp"
#include "scenario/number.hpp"
#include "scenario/sections.hpp"

namespace vff::scenario {
namespace {
constexpr int kPlanarDirections = 3;   ///< x, y and θ_z of a planar arm's hand
constexpr double kMaxPixels = 1e6;     ///< [px] camera.intrinsics entries and image_size
constexpr double kMaxFrameRate = 1e5;   ///< [Hz] camera.rate (a frame every 10 µs at most)
constexpr double kMaxLatency = 10.0;    ///< [s] camera.latency
constexpr double kMaxPixelNoise = 1e3;  ///< [image units] camera.pixel_noise
constexpr double kMaxDropout = 0.9;     ///< camera.dropout: a probability below 1 (a frame arrives now and then)
constexpr double kMaxMotionFrequency = 1e3;  ///< [Hz] target.motion.frequency: more is no motion a camera follows
constexpr size_t kMaxKnots = 100000;          ///< target.motion knots
constexpr double kMaxKnotTurn = 3.0;          ///< [rad] between two knots: the screw between them is unique below π
constexpr const char* kKnotHeader = "t,p_x,p_y,p_z,theta_x,theta_y,theta_z";

/// The knots of target.motion.kind path, each [t, p_x, p_y, p_z, θ_x, θ_y, θ_z], into mo
/// (checked; `where(i)` names knot i in an error).
void set_knots(const Reader& r, const std::vector<std::vector<double>>& rows, const std::function<std::string(size_t)>& where,
               const std::string& whole, TargetMotion& mo) {
  if (rows.size() < 2 || rows.size() > kMaxKnots)
    r.fail(whole, "a path needs 2 to " + std::to_string(kMaxKnots) + " knots, got " + std::to_string(rows.size()));
  std::vector<double> t;
  std::vector<Pose<double>> D;
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::vector<double>& k = rows[i];
    if (i == 0 && k[0] != 0.0) r.fail(where(0), "the first knot is at t = 0, got t = " + shortest(k[0]));
    if (i > 0 && !(k[0] > t.back()))
      r.fail(where(i), "knot times must increase, got t = " + shortest(k[0]) + " after " + shortest(t.back()));
    Pose<double> g;
    g.p = Vec3d(k[1], k[2], k[3]);
    const Vec3d th(k[4], k[5], k[6]);
    if (th.norm() > std::numbers::pi) r.fail(where(i), "the rotation [theta_x, theta_y, theta_z] is at most pi, got " + sig(th.norm()));
    g.R = exp_so3<double>(th);
    if (i == 0 && (g.p.norm() != 0.0 || th.norm() != 0.0))
      r.fail(where(0), "the first knot is the target's pose at t = 0 (displacement 0), got a displacement");
    if (i > 0) {
      const double turn = log_so3<double>(Mat3d(D.back().R.transpose() * g.R)).norm();
      if (turn > kMaxKnotTurn)
        r.fail(where(i), "turns by " + sig(turn) + " rad from the knot before: at most " + shortest(kMaxKnotTurn) +
                             " (a screw motion between knots is unique below pi)");
    }
    t.push_back(k[0]);
    D.push_back(g);
  }
  mo.set_path(std::move(t), std::move(D));
}

/// A path's knots from its CSV file: the header kKnotHeader, then a row per knot.
std::vector<std::vector<double>> read_knot_file(const Reader& r, const std::string& key, const std::string& file,
                                                std::vector<size_t>& lines) {
  std::ifstream in(file, std::ios::binary);
  if (!in) r.fail(key, file + ": cannot open file");
  std::vector<std::vector<double>> rows;
  std::string line;
  size_t no = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<std::string> f = split_csv(line);
    for (std::string& x : f) {
      const size_t a = x.find_first_not_of(" \t"), b = x.find_last_not_of(" \t");
      x = a == std::string::npos ? "" : x.substr(a, b - a + 1);
    }
    if (!header) {
      std::string h;
      for (size_t i = 0; i < f.size(); ++i) h += (i ? "," : "") + f[i];
      if (h != kKnotHeader) r.fail(key, file + " line " + std::to_string(no) + ": the header must be \"" + kKnotHeader + "\", got \"" + line + "\"");
      header = true;
      continue;
    }
    if (f.size() != 7) r.fail(key, file + " line " + std::to_string(no) + ": expected 7 fields, got " + std::to_string(f.size()));
    std::vector<double> v;
    for (size_t i = 0; i < 7; ++i) {
      const auto x = parse_number(f[i]);
      if (!x) r.fail(key, file + " line " + std::to_string(no) + ": field " + std::string(split_csv(kKnotHeader)[i]) + " is not a number, got \"" + f[i] + "\"");
      v.push_back(*x);
    }
    rows.push_back(std::move(v));
    lines.push_back(no);
    if (rows.size() > kMaxKnots) break;
  }
  if (!header) r.fail(key, file + ": empty (the header \"" + std::string(kKnotHeader) + "\" and a row per knot)");
  return rows;
}
}  // namespace

RobotRead read_robot(const Reader& r, const Section& top) {
  // Each kind's keys; a key of another kind is named as that kind's ("(chain only)").
  const std::vector<std::string> common{"kind", "base", "gravity", "singularity_tol", "joint_limits", "torque_limits"};
  const std::map<std::string, std::vector<std::string>> own{
      {"planar", {"lengths", "masses"}}, {"chain", {"joints", "tip"}}, {"urdf", {"urdf", "base_link", "tip_link", "tool"}}};
  std::vector<std::string> robot_keys = common;
  for (const auto& [kind, keys] : own) robot_keys.insert(robot_keys.end(), keys.begin(), keys.end());
  const Section rs0 = r.child(top, "robot", robot_keys);
  RobotRead out;
  out.kind = r.choice(rs0, "kind", "planar", {"planar", "chain", "urdf"});
  out.planar = out.kind == "planar";
  Section rs = rs0;
  for (const auto& [other, other_keys] : own) {
    if (other == out.kind) continue;
    std::vector<std::string> allowed = common;
    for (const auto& [k, keys] : own)
      if (k != other) allowed.insert(allowed.end(), keys.begin(), keys.end());
    rs = r.child(top, "robot", allowed, other_keys, "unknown key for robot.kind " + out.kind + " (" + other + " only)");
  }
  ArmSpec& arm = out.arm;
  Chain& robot = out.chain;
  const Chain def;
  json urdf_echo;
  if (out.planar) {
    arm.lengths = paper::kLengths;
    r.planar_links(rs, arm, 0, paper::kMasses);
    robot = planar_arm(arm.lengths, arm.masses);
  } else if (out.kind == "chain") {
    const auto nj = rs.get("joints");
    if (!nj) r.fail(rs.at("joints"), "must be given for robot.kind chain, got nothing");
    arm.joints = r.joints(*nj, rs.at("joints"), 0);
    arm.tip = r.vec3(rs, "tip", def.tip);
    robot.joints = arm.joints;
    robot.tip = arm.tip;
  } else {
    for (const char* k : {"urdf", "base_link", "tip_link"})
      if (!rs.has(k)) r.fail(rs.at(k), "must be given for robot.kind urdf, got nothing");
    const std::string file = r.resolve(r.text(rs, "urdf", ""));
    const std::string base_link = r.text(rs, "base_link", ""), tip_link = r.text(rs, "tip_link", "");
    const Section ts = r.child(rs, "tool", {"p", "xi_theta", "quat"});
    const Vec3d tool_p = r.vec3(ts, "p", Vec3d::Zero());
    const Rotation tool_rot = r.rotation(ts, "xi_theta", "quat", Vec3d::Zero());
    UrdfArm ua;
    try {
      ua = load_urdf(file, base_link, tip_link, Reader::pose_from(tool_p, tool_rot));
    } catch (const std::invalid_argument& e) {
      r.fail(rs.at("urdf"), e.what());
    }
    robot = ua.chain;
    out.base_link = base_link;
    out.tip_link = tip_link;
    out.tool = Reader::pose_from(tool_p, tool_rot);
    arm.joints = robot.joints;
    arm.tip = robot.tip;
    out.warnings = ua.warnings;
    urdf_echo["urdf"] = file;
    urdf_echo["base_link"] = base_link;
    urdf_echo["tip_link"] = tip_link;
    json jt;
    jt["p"] = jvec(tool_p);
    tool_rot.echo(jt, "xi_theta", "quat");
    urdf_echo["tool"] = jt;
  }
  // The controller (18) applies J_b's pseudo-inverse (MODEL.md §6): the left inverse of a
  // 6×n J_b of full column rank (n ≤ 6), the minimum-norm right inverse of a 6×7 J_b of full
  // row rank (a redundant spatial arm). A planar arm's J_b has three zero rows, so with more
  // than three links it has neither.
  const int n = robot.dof();
  if (out.planar && n > kPlanarDirections)
    r.fail(rs.at("lengths"), "a planar arm's hand moves in 3 directions (x, y, theta_z): with more than 3 links J_b "
                             "has rank 3 and neither a left nor a right inverse, which the controller (18) needs, got " +
                                 std::to_string(n) + " links");
  const Section bs = r.child(rs, "base", {"p", "xi_theta", "quat"});
  const Vec3d base_p = r.vec3(bs, "p", Vec3d::Zero());
  const Rotation base_rot = r.rotation(bs, "xi_theta", "quat", Vec3d::Zero());
  robot.base = Reader::pose_from(base_p, base_rot);
  robot.gravity = r.vec3(rs, "gravity", def.gravity);
  robot.singularity_tol = r.scalar(rs, "singularity_tol", def.singularity_tol, Rule::positive);
  const std::string limit_action = r.choice(rs, "joint_limits", "report", {"report", "stop", "ignore"});
  robot.limit_action = limit_action == "stop"     ? Chain::LimitAction::stop
                       : limit_action == "ignore" ? Chain::LimitAction::ignore
                                                  : Chain::LimitAction::report;
  const std::string torque_action = r.choice(rs, "torque_limits", "report", {"report", "saturate"});
  robot.saturate_torque = torque_action == "saturate";
  if (robot.saturate_torque &&
      std::none_of(robot.limits.begin(), robot.limits.end(), [](const JointLimits& l) { return std::isfinite(l.effort); }))
    r.fail(rs.at("torque_limits"), "saturate needs effort limits (a URDF joint's <limit effort>), and this arm has none");

  json& jr = out.echo;
  jr["kind"] = out.kind;
  if (out.planar) {
    jr["lengths"] = jvec(arm.lengths);
    jr["masses"] = jvec(arm.masses);
  } else if (out.kind == "chain") {
    jr["joints"] = jjoints(arm.joints);
    jr["tip"] = jvec(arm.tip);
  } else {
    jr.update(urdf_echo);
  }
  json jb;
  jb["p"] = jvec(base_p);
  base_rot.echo(jb, "xi_theta", "quat");
  jr["base"] = jb;
  jr["gravity"] = jvec(robot.gravity);
  jr["singularity_tol"] = robot.singularity_tol;
  jr["joint_limits"] = limit_action;
  jr["torque_limits"] = torque_action;
  return out;
}

void read_projection(const Reader& r, const Section& s, bool with_size, Camera& cam, json& e) {
  if (s.has("focal") && s.has("intrinsics"))
    r.fail(s.at("intrinsics"), "and " + s.at("focal") + " both give the focal length: give one of them");
  if (const auto n = s.get("intrinsics")) {
    const std::vector<double> v = r.numbers(*n, s.at("intrinsics"), 4, 4, "a list of 4 numbers [f_x, f_y, c_x, c_y] (pixels)");
    if (!(v[0] > 0 && v[1] > 0))
      r.fail(s.at("intrinsics"), "f_x and f_y must be > 0, got [" + shortest(v[0]) + ", " + shortest(v[1]) + "]");
    for (double x : v)
      if (!(std::abs(x) <= kMaxPixels))
        r.fail(s.at("intrinsics"), "each entry must be within ±" + shortest(kMaxPixels) + " px, got " + shortest(x));
    cam.fx = v[0];
    cam.fy = v[1];
    cam.cx = v[2];
    cam.cy = v[3];
    e["intrinsics"] = v;
  } else if (s.has("focal")) {
    cam.fx = cam.fy = r.scalar(s, "focal", cam.fx, Rule::positive);
    cam.cx = cam.cy = 0.0;
    e["focal"] = cam.fx;
  }
  if (!with_size) return;
  if (const auto n = s.get("image_size")) {
    if (!s.has("intrinsics"))
      r.fail(s.at("image_size"), "needs " + s.at("intrinsics") + " (pixels, the origin at the image's corner)");
    const std::vector<double> v = r.numbers(*n, s.at("image_size"), 2, 2, "a list of 2 numbers [width, height] (pixels)",
                                            Rule::positive);
    if (!(v[0] <= kMaxPixels && v[1] <= kMaxPixels))
      r.fail(s.at("image_size"), "must be at most " + shortest(kMaxPixels) + " px each, got [" + shortest(v[0]) + ", " +
                                     shortest(v[1]) + "]");
    cam.width = v[0];
    cam.height = v[1];
    e["image_size"] = v;
  }
}

Read<Camera> read_camera(const Reader& r, const Section& top) {
  const Section cs = r.child(top, "camera", {"p_wc", "xi_theta_wc", "quat_wc", "focal", "intrinsics", "image_size", "z_min",
                                             "rate", "latency", "pixel_noise", "dropout", "jitter", "outliers",
                                             "outlier_size", "noise_seed"});
  const Camera def;
  const Vec3d p_wc = r.vec3(cs, "p_wc", paper::kP_wc);
  const Rotation rot_wc = r.rotation(cs, "xi_theta_wc", "quat_wc", paper::kXi_wc);
  Read<Camera> out;
  Camera& camera = out.value;
  camera.g_wc = Reader::pose_from(p_wc, rot_wc);
  json projection;
  read_projection(r, cs, true, camera, projection);
  if (projection.empty()) projection["focal"] = camera.fx;  // the default: the paper's λ_f = 1
  camera.z_min = r.scalar(cs, "z_min", def.z_min, Rule::positive);
  // The measurement process (MODEL.md §4): frames, latency, noise, lost frames.
  CameraSampling& sa = camera.sampling;
  sa.rate = r.scalar_up_to(cs, "rate", def.sampling.rate, kMaxFrameRate, true);
  sa.latency = r.scalar_up_to(cs, "latency", def.sampling.latency, kMaxLatency, true);
  sa.pixel_noise = r.scalar_up_to(cs, "pixel_noise", def.sampling.pixel_noise, kMaxPixelNoise, true);
  sa.dropout = r.scalar_up_to(cs, "dropout", def.sampling.dropout, kMaxDropout, true);
  sa.jitter = r.scalar_up_to(cs, "jitter", def.sampling.jitter, kMaxLatency, true);
  sa.outliers = r.scalar_up_to(cs, "outliers", def.sampling.outliers, kMaxDropout, true);
  sa.outlier_size = r.scalar_up_to(cs, "outlier_size", def.sampling.outlier_size, kMaxPixelNoise);
  sa.seed = static_cast<std::uint64_t>(r.integer(cs, "noise_seed", static_cast<long>(def.sampling.seed), 0, kMaxExactInteger));
  const std::pair<const char*, double> per_frame[] = {
      {"pixel_noise", sa.pixel_noise}, {"dropout", sa.dropout}, {"jitter", sa.jitter}, {"outliers", sa.outliers}};
  for (const auto& [k, v] : per_frame) {
    if (cs.has(k) && v > 0 && !sa.sampled())
      r.fail(cs.at(k), "is drawn per frame: it needs camera.rate > 0 (frames per second), and the camera is continuous");
  }
  if (sa.sampled() && !(sa.jitter < 0.5 / sa.rate))
    r.fail(cs.at("jitter"), "must be below half a frame period, 0.5 / camera.rate = " + shortest(0.5 / sa.rate) +
                                " s (the frames stay in order), got " + shortest(sa.jitter));
  json& jc = out.echo;
  jc["p_wc"] = jvec(p_wc);
  rot_wc.echo(jc, "xi_theta_wc", "quat_wc");
  jc.update(projection);
  jc["z_min"] = camera.z_min;
  jc["rate"] = sa.rate;
  jc["latency"] = sa.latency;
  jc["pixel_noise"] = sa.pixel_noise;
  jc["dropout"] = sa.dropout;
  jc["jitter"] = sa.jitter;
  jc["outliers"] = sa.outliers;
  jc["outlier_size"] = sa.outlier_size;
  jc["noise_seed"] = sa.seed;
  return out;
}

/// target.motion's knots (kind path): inline, or from a CSV file (the echo has them inline).
json read_path(const Reader& r, const Section& ms, TargetMotion& mo) {
  if (ms.has("knots") == ms.has("file"))
    r.fail(ms.at(ms.has("knots") ? "file" : "knots"),
           ms.has("knots") ? "give the knots inline or in a file, not both" : "target.motion.kind path needs knots (or a file of them), got nothing");
  std::vector<std::vector<double>> rows;
  json echo = json::array();
  if (const auto n = ms.get("knots")) {
    if (!n->IsSequence()) r.fail(ms.at("knots"), "must be a list of knots [t, p_x, p_y, p_z, theta_x, theta_y, theta_z]");
    for (size_t i = 0; i < n->size() && i <= kMaxKnots; ++i)
      rows.push_back(r.numbers((*n)[i], ms.at("knots") + "[" + std::to_string(i) + "]", 7, 7,
                               "a knot [t, p_x, p_y, p_z, theta_x, theta_y, theta_z]"));
    set_knots(r, rows, [&](size_t i) { return ms.at("knots") + "[" + std::to_string(i) + "]"; }, ms.at("knots"), mo);
  } else {
    const std::string file = r.resolve(r.text(ms, "file", ""));
    std::vector<size_t> lines;
    rows = read_knot_file(r, ms.at("file"), file, lines);
    set_knots(r, rows, [&](size_t i) { return ms.at("file") + ": " + file + " line " + std::to_string(lines[i]); }, ms.at("file"), mo);
  }
  for (const auto& k : rows) echo.push_back(k);
  return echo;
}

/// target.motion (MODEL.md §2): static, a constant body twist, an oscillation along one, or
/// a piecewise screw path through knots.
json read_motion(const Reader& r, const Section& ts, TargetMotion& mo) {
  const std::vector<std::string> keys{"kind", "velocity", "amplitude", "frequency", "knots", "file"};
  const Section ms = r.child(ts, "motion", keys);
  const std::string kind = r.choice(ms, "kind", "static", {"static", "twist", "oscillation", "path"});
  mo.kind = kind == "twist" ? TargetMotion::Kind::twist
            : kind == "oscillation" ? TargetMotion::Kind::oscillation
            : kind == "path" ? TargetMotion::Kind::path
                                    : TargetMotion::Kind::fixed;
  // Each kind's own keys: another kind's is an error, not ignored.
  const std::map<std::string, std::vector<std::string>> own{
      {"static", {}}, {"twist", {"velocity"}}, {"oscillation", {"amplitude", "frequency"}}, {"path", {"knots", "file"}}};
  for (const std::string k : {"velocity", "amplitude", "frequency", "knots", "file"}) {
    const auto& mine = own.at(kind);
    if (ms.has(k) && std::find(mine.begin(), mine.end(), k) == mine.end())
      r.fail(ms.at(k), "is not a key of target.motion.kind " + kind + " (" +
                           (k == "velocity" ? "twist" : k == "knots" || k == "file" ? "path" : "oscillation") + " only)");
  }
  auto six = [&](const char* key) {
    const auto node = ms.get(key);
    if (!node) r.fail(ms.at(key), "must be given for target.motion.kind " + kind + ", got nothing");
    const std::vector<double> v = r.numbers(*node, ms.at(key), 6, 6, "a list of 6 numbers [v_x, v_y, v_z, w_x, w_y, w_z]");
    return Vec6d(Eigen::Map<const Vec6d>(v.data()));
  };
  json e{{"kind", kind}};
  if (mo.kind == TargetMotion::Kind::twist) {
    mo.xi = six("velocity");
    e["velocity"] = jvec(mo.xi);
  } else if (mo.kind == TargetMotion::Kind::oscillation) {
    mo.xi = six("amplitude");
    mo.frequency = r.scalar_up_to(ms, "frequency", 1.0, kMaxMotionFrequency);
    e["amplitude"] = jvec(mo.xi);
    e["frequency"] = mo.frequency;
  } else if (mo.kind == TargetMotion::Kind::path) {
    e["knots"] = read_path(r, ms, mo);
  }
  return e;
}

Read<Target> read_target(const Reader& r, const Section& top) {
  const Section ts = r.child(top, "target", {"p_wo", "xi_theta_wo", "quat_wo", "features", "motion"});
  const Vec3d p_wo = r.vec3(ts, "p_wo", paper::kP_wo);
  const Rotation rot_wo = r.rotation(ts, "xi_theta_wo", "quat_wo", Vec3d::Zero());
  Read<Target> out;
  Target& target = out.value;
  target.g_wo = Reader::pose_from(p_wo, rot_wo);
  if (const auto nf = ts.get("features"))
    target.features = r.features(*nf, ts.at("features"), 0);
  else
    target.features = paper::kFeatures;
  json& jt = out.echo;
  jt["p_wo"] = jvec(p_wo);
  rot_wo.echo(jt, "xi_theta_wo", "quat_wo");
  json jf = json::array();
  for (const auto& p : target.features) jf.push_back(jvec(p));
  jt["features"] = jf;
  jt["motion"] = read_motion(r, ts, target.motion);
  return out;
}

ContactRead read_contact(const Reader& r, const Section& top) {
  const Section ks = r.child(top, "contact", {"model", "normal", "offset", "baumgarte_zeta", "baumgarte_omega",
                                              "restitution", "landing_speed", "impact_map", "integrate_impulse", "max_events",
                                              "stiffness", "damping", "moves_with_target"});
  ContactRead out;
  ContactParams& contact = out.contact;
  Surface& surface = out.surface;
  const ContactParams def;
  const Surface def_surface;  // MODEL.md §11: the plane x_w = 0.44, n = (−1, 0, 0), d = −0.44
  const std::string contact_model = r.choice(ks, "model", def.kind == ContactParams::Kind::rigid ? "rigid" : "compliant",
                                             {"rigid", "compliant"});
  contact.kind = contact_model == "rigid" ? ContactParams::Kind::rigid : ContactParams::Kind::compliant;
  surface.n = r.unit_vector(ks, "normal", def_surface.n);
  surface.d = r.scalar(ks, "offset", def_surface.d, Rule::any);
  surface.moves = r.boolean(ks, "moves_with_target", def_surface.moves);
  contact.zeta = r.scalar(ks, "baumgarte_zeta", def.zeta, Rule::positive);
  contact.omega_b = r.scalar_up_to(ks, "baumgarte_omega", def.omega_b, kMaxBaumgarteOmega);
  contact.restitution = r.scalar(ks, "restitution", def.restitution, Rule::unit_interval);
  contact.landing_speed = r.scalar(ks, "landing_speed", def.landing_speed, Rule::nonneg);
  const std::string impact_map = r.choice(
      ks, "impact_map", def.impact_map == ContactParams::ImpactMap::plant ? "plant" : "closed_loop", {"plant", "closed_loop"});
  contact.impact_map = impact_map == "plant" ? ContactParams::ImpactMap::plant : ContactParams::ImpactMap::closed_loop;
  contact.integrate_impulse = r.boolean(ks, "integrate_impulse", def.integrate_impulse);
  contact.max_events = static_cast<int>(r.integer(ks, "max_events", def.max_events, 1, kMaxInt));
  contact.stiffness = r.scalar_up_to(ks, "stiffness", def.stiffness, kMaxStiffness);
  contact.damping = r.scalar_up_to(ks, "damping", def.damping, kMaxDamping, true);
  out.echo = {{"model", contact_model},
              {"normal", jvec(surface.n)},
              {"offset", surface.d},
              {"moves_with_target", surface.moves},
              {"baumgarte_zeta", contact.zeta},
              {"baumgarte_omega", contact.omega_b},
              {"restitution", contact.restitution},
              {"landing_speed", contact.landing_speed},
              {"impact_map", impact_map},
              {"integrate_impulse", contact.integrate_impulse},
              {"max_events", contact.max_events},
              {"stiffness", contact.stiffness},
              {"damping", contact.damping}};
  return out;
}

}  // namespace vff::scenario
