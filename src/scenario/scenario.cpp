// Scenario loader: YAML → validated, completed Model (schema: models/README.md).
//
// Strictness is the point. Every map is checked against its list of keys before any value
// is read, every number goes through one parser (decimals and the forms [-][a*]pi[/b]),
// and every check names the key path and shows the value as the user wrote it. Defaults
// are the paper scenario of MODEL.md §11 and are filled in here, in one place; the echo is
// written from the resolved values, so loading an echo reproduces it exactly.
#include "scenario/scenario.hpp"
#include "scenario/format.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <regex>
#include <sstream>
#include <utility>
#include <vector>

namespace vff {
namespace {

using json = nlohmann::json;
using Vec4d = Vec4<double>;

constexpr double kUnitTol = 1e-9;         ///< | |v| − 1 | for axes, normals, quaternions
constexpr double kConstraintTol = 1e-9;   ///< model A: |φ(q0)| [m] and |J_φᵀ s0 + α F_e0|
constexpr double kIkResidualTol = 1e-10;  ///< |log(g_wh(q_goal)⁻¹ g_wh_goal)| accepted
constexpr double kIkStopResidual = 1e-14; ///< the Levenberg–Marquardt iteration stops below this
constexpr double kInertiaTol = 1e-12;     ///< symmetry / PSD of a 3×3 inertia, relative to its size
constexpr double kCollinearTol = 1e-9;    ///< σ₂/σ₁ of the centred features: below is "on one line"
constexpr double kGradTol = 1e-12;        ///< |∇φ| at the goal below this [m/rad] is degenerate
constexpr std::size_t kMaxShown = 160;    ///< longest offending value quoted in a message
constexpr int kDefaultLinks = 3;

const std::vector<double> kPaperLengths{0.2, 0.2, 0.1};
const std::vector<double> kPaperMasses{1.0, 1.0, 0.5};

// ---------------------------------------------------------------------------------------
// Text helpers

template <class V> std::string show_values(const V& v) {
  std::string s = "[";
  for (int i = 0; i < static_cast<int>(v.size()); ++i) s += (i ? ", " : "") + shortest(v[i]);
  return s + "]";
}

std::string show_node_full(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return n.Scalar().empty() ? "\"\"" : n.Scalar();
    case YAML::NodeType::Sequence: {
      std::string s = "[";
      bool first = true;
      for (const auto& e : n) {
        s += (first ? "" : ", ") + show_node_full(e);
        first = false;
      }
      return s + "]";
    }
    case YAML::NodeType::Map: {
      std::string s = "{";
      bool first = true;
      for (const auto& kv : n) {
        s += (first ? "" : ", ") + show_node_full(kv.first) + ": " + show_node_full(kv.second);
        first = false;
      }
      return s + "}";
    }
    default:
      return "nothing";
  }
}

/// The offending value as written (flow style, on one line, shortened if long).
std::string show(const YAML::Node& n) {
  std::string s = show_node_full(n);
  if (s.size() > kMaxShown) s = s.substr(0, kMaxShown - 3) + "...";
  return s;
}

std::string sub(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
std::string idx(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

// ---------------------------------------------------------------------------------------
// Numbers: decimals, or [-][a*]pi[/b] with a, b unsigned decimals.

std::optional<double> parse_decimal(const std::string& s) {
  std::string t = s;
  if (!t.empty() && t[0] == '+') t.erase(0, 1);
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<double> parse_number(std::string s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  if (b == std::string::npos) return std::nullopt;
  s = s.substr(b, e - b + 1);
  static const std::string kNum = R"((?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)";
  static const std::regex kDecimal("^[+-]?" + kNum + "$");
  static const std::regex kPi("^(-)?\\s*(?:(" + kNum + ")\\s*\\*\\s*)?pi(?:\\s*/\\s*(" + kNum + "))?$");
  if (std::regex_match(s, kDecimal)) return parse_decimal(s);
  std::smatch m;
  if (!std::regex_match(s, m, kPi)) return std::nullopt;
  double v = std::numbers::pi;
  if (m[2].matched) {
    const auto a = parse_decimal(m[2].str());
    if (!a) return std::nullopt;
    v = *a * v;
  }
  if (m[3].matched) {
    const auto d = parse_decimal(m[3].str());
    if (!d || *d == 0) return std::nullopt;
    v = v / *d;
  }
  if (m[1].matched) v = -v;
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

// ---------------------------------------------------------------------------------------
// JSON helpers for the echo

template <class V> json jvec(const V& v) {
  json a = json::array();
  for (int i = 0; i < static_cast<int>(v.size()); ++i) a.push_back(static_cast<double>(v[i]));
  return a;
}

json jinertia(const Mat3d& I) {
  const bool diagonal = I(0, 1) == 0 && I(0, 2) == 0 && I(1, 0) == 0 && I(1, 2) == 0 && I(2, 0) == 0 && I(2, 1) == 0;
  if (diagonal) return jvec(Vec3d(I.diagonal()));
  json a = json::array();
  for (int r = 0; r < 3; ++r) a.push_back(jvec(Vec3d(I.row(r).transpose())));
  return a;
}

// ---------------------------------------------------------------------------------------

/// A YAML mapping whose keys have been checked against the allowed list.
struct Section {
  std::string path;
  std::vector<std::pair<std::string, YAML::Node>> items;

  /// The value of `key`, or nothing if it is absent or null (a null value means "default").
  std::optional<YAML::Node> get(const std::string& key) const {
    for (const auto& [k, v] : items)
      if (k == key) {
        if (v.IsNull()) return std::nullopt;
        return v;
      }
    return std::nullopt;
  }
  bool has(const std::string& key) const { return get(key).has_value(); }
  std::string at(const std::string& key) const { return sub(path, key); }
};

/// A rotation given either as a rotation vector ξθ or as a unit quaternion (w, x, y, z).
struct Rotation {
  bool is_quat = false;
  Vec3d xi = Vec3d::Zero();
  Vec4d quat = Vec4d(1, 0, 0, 0);
  Mat3d R() const { return is_quat ? R_from_quat<double>(quat) : exp_so3<double>(xi); }
  void echo(json& j, const std::string& xi_key, const std::string& quat_key) const {
    if (is_quat)
      j[quat_key] = jvec(quat);
    else
      j[xi_key] = jvec(xi);
  }
};

struct Num {
  double v;
  std::string raw;  ///< as written
};

enum class Rule { any, positive, nonneg, unit_interval, rtol };

/// Planar link data or chain joints, as the plant or the controller's copy has them.
struct ArmSpec {
  std::vector<double> lengths, masses;  // planar
  std::vector<Joint> joints;            // chain
  Vec3d tip = Vec3d::Zero();            // chain
};

class Loader {
 public:
  explicit Loader(std::string source) : src_(std::move(source)) {}

  Model build(const YAML::Node& root);

 private:
  std::string src_;

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw ScenarioError(src_ + ": " + path + ": " + what);
  }

  // ---- structure ----------------------------------------------------------------------

  /// Checks that `n` is a mapping (or absent/null: empty) whose keys are all in `allowed`
  /// and unique; keys in `elsewhere` get `elsewhere_msg` instead of "unknown key".
  Section section(const YAML::Node& n, const std::string& path, const std::vector<std::string>& allowed,
                  const std::vector<std::string>& elsewhere = {}, const std::string& elsewhere_msg = "") const {
    Section s{path, {}};
    if (!n.IsDefined() || n.IsNull()) return s;
    if (!n.IsMap()) fail(path.empty() ? "(document)" : path, "must be a mapping of keys, got " + show(n));
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(path.empty() ? "(document)" : path, "keys must be plain names, got " + show(kv.first));
      const std::string key = kv.first.Scalar();
      const std::string p = sub(path, key);
      for (const auto& [k, v] : s.items)
        if (k == key) fail(p, "duplicate key");
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        if (std::find(elsewhere.begin(), elsewhere.end(), key) != elsewhere.end()) fail(p, elsewhere_msg);
        fail(p, "unknown key");
      }
      s.items.emplace_back(key, kv.second);
    }
    return s;
  }

  Section child(const Section& parent, const std::string& key, const std::vector<std::string>& allowed,
                const std::vector<std::string>& elsewhere = {}, const std::string& elsewhere_msg = "") const {
    const auto n = parent.get(key);
    return section(n ? *n : YAML::Node(), parent.at(key), allowed, elsewhere, elsewhere_msg);
  }

  // ---- scalars ------------------------------------------------------------------------

  Num number(const YAML::Node& n, const std::string& path) const {
    if (n.IsScalar())
      if (const auto v = parse_number(n.Scalar())) return {*v, n.Scalar()};
    fail(path, "must be a number (or [-][a*]pi[/b]), got " + show(n));
  }

  double check(const Num& x, Rule rule, const std::string& path) const {
    switch (rule) {
      case Rule::any:
        break;
      case Rule::positive:
        if (!(x.v > 0)) fail(path, "must be > 0, got " + x.raw);
        break;
      case Rule::nonneg:
        if (!(x.v >= 0)) fail(path, "must be >= 0, got " + x.raw);
        break;
      case Rule::unit_interval:
        if (!(x.v >= 0 && x.v <= 1)) fail(path, "must be in [0, 1], got " + x.raw);
        break;
      case Rule::rtol:
        if (!(x.v > 0 && x.v <= 1e-2)) fail(path, "must be in (0, 0.01], got " + x.raw);
        break;
    }
    return x.v;
  }

  double scalar(const Section& s, const std::string& key, double def, Rule rule) const {
    const auto n = s.get(key);
    if (!n) return def;
    return check(number(*n, s.at(key)), rule, s.at(key));
  }

  long integer(const Section& s, const std::string& key, long def, long lo) const {
    const auto n = s.get(key);
    if (!n) return def;
    const Num x = number(*n, s.at(key));
    if (!(x.v == std::floor(x.v) && x.v >= static_cast<double>(lo) && x.v <= 9.0e15))
      fail(s.at(key), "must be an integer >= " + std::to_string(lo) + ", got " + x.raw);
    return static_cast<long>(x.v);
  }

  bool boolean(const Section& s, const std::string& key, bool def) const {
    const auto n = s.get(key);
    if (!n) return def;
    if (n->IsScalar()) {
      const std::string& t = n->Scalar();
      if (t == "true" || t == "True" || t == "TRUE") return true;
      if (t == "false" || t == "False" || t == "FALSE") return false;
    }
    fail(s.at(key), "must be true or false, got " + show(*n));
  }

  std::string text(const Section& s, const std::string& key, const std::string& def) const {
    const auto n = s.get(key);
    if (!n) return def;
    if (!n->IsScalar()) fail(s.at(key), "must be a string, got " + show(*n));
    return n->Scalar();
  }

  std::string choice(const Section& s, const std::string& key, const std::string& def,
                     const std::vector<std::string>& options) const {
    const auto n = s.get(key);
    if (!n) return def;
    if (n->IsScalar() && std::find(options.begin(), options.end(), n->Scalar()) != options.end()) return n->Scalar();
    std::string list;
    for (std::size_t i = 0; i < options.size(); ++i) list += (i ? ", " : "") + options[i];
    fail(s.at(key), "must be one of " + list + ", got " + show(*n));
  }

  // ---- lists --------------------------------------------------------------------------

  /// A list of lo..hi numbers, each checked against `rule`; `what` describes the expected shape.
  std::vector<double> numbers(const YAML::Node& n, const std::string& path, std::size_t lo, std::size_t hi,
                              const std::string& what, Rule rule = Rule::any) const {
    if (!n.IsSequence() || n.size() < lo || n.size() > hi) fail(path, "must be " + what + ", got " + show(n));
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(check(number(n[i], idx(path, i)), rule, idx(path, i)));
    return v;
  }

  Vec3d vec3(const YAML::Node& n, const std::string& path) const {
    const auto v = numbers(n, path, 3, 3, "a list of 3 numbers");
    return Vec3d(v[0], v[1], v[2]);
  }

  Vec3d vec3(const Section& s, const std::string& key, const Vec3d& def) const {
    const auto n = s.get(key);
    return n ? vec3(*n, s.at(key)) : def;
  }

  /// A joint-space vector: exactly `count` numbers.
  VecNd joint_vector(const YAML::Node& n, const std::string& path, int count, const std::string& per) const {
    const auto v = numbers(n, path, count, count, "a list of " + std::to_string(count) + " numbers (" + per + ")");
    VecNd out(count);
    for (int i = 0; i < count; ++i) out(i) = v[i];
    return out;
  }

  /// A gain: a positive scalar broadcast to `count` entries or a list of `count` positive numbers.
  /// `out` holds the default on entry (sized `count`) and is left alone if the key is absent.
  template <class V> void gain(const Section& s, const std::string& key, int count, V& out) const {
    const auto n = s.get(key);
    if (!n) return;
    if (n->IsScalar()) {
      out.setConstant(check(number(*n, s.at(key)), Rule::positive, s.at(key)));
      return;
    }
    const std::string c = std::to_string(count);
    const auto v = numbers(*n, s.at(key), count, count, "a number or a list of " + c + " numbers", Rule::positive);
    for (int i = 0; i < count; ++i) out(i) = v[i];
  }

  /// A unit 3-vector (joint axis, surface normal): non-zero, then unit to kUnitTol.
  Vec3d unit_vector(const Section& s, const std::string& key, const Vec3d& def) const {
    const auto n = s.get(key);
    if (!n) return def;
    const Vec3d v = vec3(*n, s.at(key));
    if (!(v.norm() > 0)) fail(s.at(key), "must be a non-zero vector, got " + show(*n));
    if (!(std::abs(v.norm() - 1) <= kUnitTol))
      fail(s.at(key), "must be a unit vector (| |v| - 1 | <= 1e-9), got " + show(*n));
    return v;
  }

  Rotation rotation(const Section& s, const std::string& xi_key, const std::string& quat_key, const Vec3d& def_xi) const {
    const auto nx = s.get(xi_key), nq = s.get(quat_key);
    Rotation r;
    r.xi = def_xi;
    if (nx && nq) fail(s.at(quat_key), "give either " + xi_key + " or " + quat_key + ", not both, got " + show(*nq));
    if (nx) r.xi = vec3(*nx, s.at(xi_key));
    if (nq) {
      const auto v = numbers(*nq, s.at(quat_key), 4, 4, "a list of 4 numbers [w, x, y, z]");
      r.is_quat = true;
      r.quat = Vec4d(v[0], v[1], v[2], v[3]);
      if (!(std::abs(r.quat.norm() - 1) <= kUnitTol))
        fail(s.at(quat_key), "must be a unit quaternion [w, x, y, z] (| |q| - 1 | <= 1e-9), got " + show(*nq));
    }
    return r;
  }

  std::vector<Vec3d> features(const YAML::Node& n, const std::string& path, int required_count) const {
    const std::string what = "a list of 3 to " + std::to_string(kMaxFeatures) + " points [x, y, z]";
    if (!n.IsSequence()) fail(path, "must be " + what + ", got " + show(n));
    const int m = static_cast<int>(n.size());
    if (m < 3 || m > kMaxFeatures)
      fail(path, "must have 3 to " + std::to_string(kMaxFeatures) + " points, got " + std::to_string(m));
    if (required_count > 0 && m != required_count)
      fail(path, "must have " + std::to_string(required_count) + " points (as many as target.features), got " +
                     std::to_string(m));
    std::vector<Vec3d> s;
    for (int i = 0; i < m; ++i) s.push_back(vec3(n[i], idx(path, i)));
    // not all on one line: the centred 3×m spread has rank ≥ 2
    Vec3d c = Vec3d::Zero();
    for (const auto& p : s) c += p / m;
    Eigen::Matrix<double, 3, Eigen::Dynamic> D(3, m);
    for (int i = 0; i < m; ++i) D.col(i) = s[i] - c;
    const Eigen::JacobiSVD<Eigen::Matrix<double, 3, Eigen::Dynamic>> svd(D);
    const auto sv = svd.singularValues();
    if (!(sv(1) > kCollinearTol * sv(0))) fail(path, "must not all lie on one line, got " + show(n));
    return s;
  }

  Pose<double> pose_from(const Vec3d& p, const Rotation& r) const {
    Pose<double> g;
    g.p = p;
    g.R = r.R();
    return g;
  }

  // ---- robot --------------------------------------------------------------------------

  Mat3d inertia(const YAML::Node& n, const std::string& path) const {
    const std::string what = "a list [Ixx, Iyy, Izz] or a 3x3 matrix";
    if (!n.IsSequence() || n.size() != 3) fail(path, "must be " + what + ", got " + show(n));
    Mat3d I = Mat3d::Zero();
    if (n[0].IsSequence()) {
      for (int r = 0; r < 3; ++r) {
        if (!n[r].IsSequence()) fail(path, "must be " + what + ", got " + show(n));
        I.row(r) = vec3(n[r], idx(path, r)).transpose();
      }
      const double scale = std::max(1.0, I.cwiseAbs().maxCoeff());
      if (!((I - I.transpose()).cwiseAbs().maxCoeff() <= kInertiaTol * scale))
        fail(path, "must be symmetric, got " + show(n));
      const double lmin = Eigen::SelfAdjointEigenSolver<Mat3d>(I, Eigen::EigenvaluesOnly).eigenvalues()(0);
      if (!(lmin >= -kInertiaTol * scale))
        fail(path, "must be positive semi-definite (smallest eigenvalue " + sig(lmin) + "), got " + show(n));
    } else {
      const auto v = numbers(n, path, 3, 3, what, Rule::nonneg);
      I = Vec3d(v[0], v[1], v[2]).asDiagonal();
    }
    return I;
  }

  std::vector<Joint> joints(const YAML::Node& n, const std::string& path, int required_count) const {
    const std::string what = "a list of 1 to " + std::to_string(kMaxDof) + " joints";
    if (!n.IsSequence() || n.size() < 1 || n.size() > static_cast<std::size_t>(kMaxDof))
      fail(path, "must be " + what + ", got " + show(n));
    if (required_count > 0 && static_cast<int>(n.size()) != required_count)
      fail(path, "must have " + std::to_string(required_count) + " joints (as many as robot.joints), got " +
                     std::to_string(n.size()));
    std::vector<Joint> out;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const Section js = section(n[i], idx(path, i), {"axis", "offset", "mass", "com", "inertia"});
      Joint j;
      j.axis = unit_vector(js, "axis", j.axis);
      j.offset = vec3(js, "offset", j.offset);
      j.mass = scalar(js, "mass", j.mass, Rule::positive);
      j.com = vec3(js, "com", j.com);
      if (const auto in = js.get("inertia")) j.inertia = inertia(*in, js.at("inertia"));
      out.push_back(j);
    }
    return out;
  }

  /// lengths and masses of a planar arm; `required_count` > 0 fixes n (the controller's copy).
  void planar_links(const Section& s, ArmSpec& arm, int required_count, const std::vector<double>& def_masses) const {
    const auto nl = s.get("lengths");
    if (nl) {
      if (required_count > 0)
        arm.lengths = numbers(*nl, s.at("lengths"), required_count, required_count,
                              "a list of " + std::to_string(required_count) + " numbers (one per joint of robot)",
                              Rule::positive);
      else
        arm.lengths = numbers(*nl, s.at("lengths"), 1, kMaxDof,
                              "a list of 1 to " + std::to_string(kMaxDof) + " numbers", Rule::positive);
    }
    const int n = static_cast<int>(arm.lengths.size());
    if (const auto nm = s.get("masses")) {
      arm.masses = numbers(*nm, s.at("masses"), n, n,
                           "a list of " + std::to_string(n) + " numbers (one per link of robot.lengths)", Rule::positive);
    } else if (static_cast<int>(def_masses.size()) == n) {
      arm.masses = def_masses;
    } else {
      fail(s.at("masses"), "must be given when robot.lengths does not have " + std::to_string(def_masses.size()) +
                               " entries, got nothing");
    }
  }

  // ---- the goal configuration -----------------------------------------------------------

  /// Levenberg–Marquardt on r(q) = log(g_wh(q)⁻¹ g_goal) (body frame) from q: each step solves
  /// [J_b; √μ I] Δq ≈ [r; 0] by least squares, so directions the arm cannot move in (for the
  /// planar arm v_z, ω_x, ω_y) are simply not fitted. Returns q and |r(q)|.
  static std::pair<VecNd, double> goal_configuration(const Chain& chain, const Pose<double>& g_goal, VecNd q) {
    const int n = chain.dof();
    auto residual = [&](const VecNd& qq) {
      const Pose<double> h = hand_pose<double>(chain, qq);
      return log_se3<double>(h.inverse() * g_goal);
    };
    Vec6d r = residual(q);
    double cost = r.norm();
    double mu = 1e-6;
    for (int it = 0; it < 1000 && cost > kIkStopResidual; ++it) {
      const Kinematics<double> k = forward_kinematics<double>(chain, q);
      LsqMat<double> A = LsqMat<double>::Zero(6 + n, n);
      A.topRows(6) = k.J_b;
      A.bottomRows(n) = std::sqrt(mu) * MatNd::Identity(n, n);
      LsqVecR<double> b = LsqVecR<double>::Zero(6 + n);
      b.head(6) = r;
      const LsqVecC<double> dq = lsq_solve(A, b);
      const VecNd q_new = q + VecNd(dq);
      const Vec6d r_new = residual(q_new);
      if (r_new.norm() < cost) {
        q = q_new;
        r = r_new;
        cost = r.norm();
        mu = std::max(mu / 10, 1e-16);
        if (dq.norm() < 1e-15) break;
      } else {
        mu *= 10;
        if (mu > 1e8) break;
      }
    }
    return {q, cost};
  }
};

Model Loader::build(const YAML::Node& root) {
  Model model;
  model.source = src_;
  const Section top = section(root, "", {"name", "description", "robot", "camera", "target", "contact", "controller",
                                         "initial", "simulation", "excitation", "certificate", "tuning", "derived"});
  // `derived` is output only (the echo writes it); its content is ignored on input.

  // ---- name ---------------------------------------------------------------------------
  std::string def_name = std::filesystem::path(src_).stem().string();
  for (char& c : def_name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) c = '_';
  if (def_name.empty()) def_name = "scenario";
  model.name = text(top, "name", def_name);
  {
    bool ok = !model.name.empty();
    for (char c : model.name)
      ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.');
    if (!ok) fail("name", "must be a non-empty name of letters, digits, '_', '-' and '.', got " + model.name);
  }
  const std::string description = text(top, "description", "");

  // ---- robot --------------------------------------------------------------------------
  const std::vector<std::string> robot_keys{"kind", "lengths", "masses", "joints", "tip", "base", "gravity",
                                            "singularity_tol"};
  const Section rs0 = child(top, "robot", robot_keys);
  const std::string kind = choice(rs0, "kind", "planar", {"planar", "chain"});
  const bool planar = kind == "planar";
  const Section rs = planar ? child(top, "robot", {"kind", "lengths", "masses", "base", "gravity", "singularity_tol"},
                                    {"joints", "tip"}, "unknown key for robot.kind planar (chain only)")
                            : child(top, "robot", {"kind", "joints", "tip", "base", "gravity", "singularity_tol"},
                                    {"lengths", "masses"}, "unknown key for robot.kind chain (planar only)");
  ArmSpec arm;
  Chain& robot = model.plant.robot;
  if (planar) {
    arm.lengths = kPaperLengths;
    planar_links(rs, arm, 0, kPaperMasses);
    robot = planar_arm(arm.lengths, arm.masses);
  } else {
    const auto nj = rs.get("joints");
    if (!nj) fail(rs.at("joints"), "must be given for robot.kind chain, got nothing");
    arm.joints = joints(*nj, rs.at("joints"), 0);
    arm.tip = vec3(rs, "tip", Vec3d::Zero());
    robot.joints = arm.joints;
    robot.tip = arm.tip;
  }
  const int n = robot.dof();
  const Section bs = child(rs, "base", {"p", "xi_theta", "quat"});
  const Vec3d base_p = vec3(bs, "p", Vec3d::Zero());
  const Rotation base_rot = rotation(bs, "xi_theta", "quat", Vec3d::Zero());
  robot.base = pose_from(base_p, base_rot);
  robot.gravity = vec3(rs, "gravity", Vec3d(0, 0, -9.81));
  robot.singularity_tol = scalar(rs, "singularity_tol", 1e-3, Rule::positive);

  // ---- camera -------------------------------------------------------------------------
  const Section cs = child(top, "camera", {"p_wc", "xi_theta_wc", "quat_wc", "focal", "z_min"});
  const Vec3d p_wc = vec3(cs, "p_wc", Vec3d(0.47, 0.05, 1.0));
  // MODEL.md §11: Rx(π) so that the +z optical axis looks down at the target
  const Rotation rot_wc = rotation(cs, "xi_theta_wc", "quat_wc", Vec3d(std::numbers::pi, 0, 0));
  Camera& camera = model.plant.camera;
  camera.g_wc = pose_from(p_wc, rot_wc);
  camera.focal = scalar(cs, "focal", 1.0, Rule::positive);
  camera.z_min = scalar(cs, "z_min", 1e-3, Rule::positive);

  // ---- target -------------------------------------------------------------------------
  const Section ts = child(top, "target", {"p_wo", "xi_theta_wo", "quat_wo", "features"});
  const Vec3d p_wo = vec3(ts, "p_wo", Vec3d(0.47, 0.05, 0.0));
  const Rotation rot_wo = rotation(ts, "xi_theta_wo", "quat_wo", Vec3d::Zero());
  Target& target = model.plant.target;
  target.g_wo = pose_from(p_wo, rot_wo);
  if (const auto nf = ts.get("features"))
    target.features = features(*nf, ts.at("features"), 0);
  else
    target.features = {Vec3d(0.03, 0.03, 0), Vec3d(-0.03, 0.03, 0), Vec3d(-0.03, -0.03, 0), Vec3d(0.03, -0.03, 0)};

  // ---- contact ------------------------------------------------------------------------
  const Section ks = child(top, "contact", {"model", "normal", "offset", "baumgarte_zeta", "baumgarte_omega",
                                            "restitution", "impact_map", "integrate_impulse", "max_events",
                                            "stiffness", "damping"});
  ContactParams& contact = model.plant.contact;
  Surface& surface = model.plant.surface;
  const std::string contact_model = choice(ks, "model", "rigid", {"rigid", "compliant"});
  contact.kind = contact_model == "rigid" ? ContactParams::Kind::rigid : ContactParams::Kind::compliant;
  surface.n = unit_vector(ks, "normal", Vec3d(-1, 0, 0));
  // MODEL.md §11: the plane x_w = 0.44 with n = (−1, 0, 0), i.e. nᵀx = d with d = −0.44
  surface.d = scalar(ks, "offset", -0.44, Rule::any);
  contact.zeta = scalar(ks, "baumgarte_zeta", 1.0, Rule::positive);
  contact.omega_b = scalar(ks, "baumgarte_omega", 50.0, Rule::positive);
  contact.restitution = scalar(ks, "restitution", 0.0, Rule::unit_interval);
  const std::string impact_map = choice(ks, "impact_map", "plant", {"plant", "closed_loop"});
  contact.impact_map = impact_map == "plant" ? ContactParams::ImpactMap::plant : ContactParams::ImpactMap::closed_loop;
  contact.integrate_impulse = boolean(ks, "integrate_impulse", true);
  contact.max_events = static_cast<int>(integer(ks, "max_events", 100, 1));
  contact.stiffness = scalar(ks, "stiffness", 1e5, Rule::positive);
  contact.damping = scalar(ks, "damping", 1e3, Rule::nonneg);

  // ---- controller ---------------------------------------------------------------------
  const Section gs = child(top, "controller", {"K_s", "k_F", "alpha", "K_c", "K_e", "lambda_d", "f_n_d", "p_d",
                                               "xi_theta_d", "quat_d", "project_in_free_flight", "model", "fault"});
  ControllerParams& ctrl = model.ctrl;
  Gains& gains = ctrl.gains;
  gains.K_s.setConstant(n, 10.0);
  gain(gs, "K_s", n, gains.K_s);
  gains.k_F = scalar(gs, "k_F", 25.0, Rule::positive);
  gains.alpha = scalar(gs, "alpha", 1.0, Rule::positive);
  gains.K_c << 40, 40, 20, 20, 20, 40;
  gain(gs, "K_c", 6, gains.K_c);
  gains.K_e.setConstant(50.0);
  gain(gs, "K_e", 6, gains.K_e);
  if (gs.has("lambda_d") && gs.has("f_n_d"))
    fail(gs.at("f_n_d"), "give either lambda_d or f_n_d, not both, got " + show(*gs.get("f_n_d")));
  const bool force_in_newton = gs.has("f_n_d");
  ctrl.lambda_d = scalar(gs, "lambda_d", 5.0, Rule::nonneg);
  const double f_n_d = scalar(gs, "f_n_d", 0.0, Rule::nonneg);
  const Vec3d p_d = vec3(gs, "p_d", Vec3d(0.03, 0, 0));
  const Rotation rot_d = rotation(gs, "xi_theta_d", "quat_d", Vec3d::Zero());
  ctrl.g_d = pose_from(p_d, rot_d);
  ctrl.project_in_free_flight = boolean(gs, "project_in_free_flight", true);
  const std::string fault =
      choice(gs, "fault", "none", {"none", "drop_wrench_term", "flip_u_e", "non_christoffel_coriolis"});
  ctrl.fault = fault == "none"               ? Fault::none
               : fault == "drop_wrench_term" ? Fault::drop_wrench_term
               : fault == "flip_u_e"         ? Fault::flip_u_e
                                             : Fault::non_christoffel_coriolis;

  // the controller's own copy of the model: the plant's, overridden key by key
  ctrl.robot = robot;
  ctrl.camera = camera;
  ctrl.features = target.features;
  ctrl.surface = surface;
  const std::vector<std::string> cam_keys{"p_wc", "xi_theta_wc", "quat_wc", "focal", "features"};
  std::vector<std::string> cm_keys = cam_keys, cm_other;
  if (planar) {
    cm_keys.insert(cm_keys.end(), {"lengths", "masses"});
    cm_other = {"joints", "tip"};
  } else {
    cm_keys.insert(cm_keys.end(), {"joints", "tip"});
    cm_other = {"lengths", "masses"};
  }
  const bool has_ctrl_model = gs.has("model");
  const Section ms = child(gs, "model", cm_keys, cm_other, "unknown key for robot.kind " + kind);
  json ctrl_model_echo = json::object();
  ArmSpec carm = arm;
  if (planar && (ms.has("lengths") || ms.has("masses"))) {
    planar_links(ms, carm, n, arm.masses);
    ctrl.robot = planar_arm(carm.lengths, carm.masses);
    ctrl.robot.base = robot.base;
    ctrl.robot.gravity = robot.gravity;
    ctrl.robot.singularity_tol = robot.singularity_tol;
    if (ms.has("lengths")) ctrl_model_echo["lengths"] = jvec(carm.lengths);
    if (ms.has("masses")) ctrl_model_echo["masses"] = jvec(carm.masses);
  }
  if (!planar) {
    if (const auto nj = ms.get("joints")) {
      ctrl.robot.joints = joints(*nj, ms.at("joints"), n);
      json js = json::array();
      for (const Joint& j : ctrl.robot.joints)
        js.push_back({{"axis", jvec(j.axis)}, {"offset", jvec(j.offset)}, {"mass", j.mass}, {"com", jvec(j.com)},
                      {"inertia", jinertia(j.inertia)}});
      ctrl_model_echo["joints"] = js;
    }
    if (ms.has("tip")) {
      ctrl.robot.tip = vec3(ms, "tip", robot.tip);
      ctrl_model_echo["tip"] = jvec(ctrl.robot.tip);
    }
  }
  if (ms.has("p_wc")) {
    ctrl.camera.g_wc.p = vec3(ms, "p_wc", p_wc);
    ctrl_model_echo["p_wc"] = jvec(ctrl.camera.g_wc.p);
  }
  if (ms.has("xi_theta_wc") || ms.has("quat_wc")) {
    const Rotation r = rotation(ms, "xi_theta_wc", "quat_wc", Vec3d::Zero());
    ctrl.camera.g_wc.R = r.R();
    r.echo(ctrl_model_echo, "xi_theta_wc", "quat_wc");
  }
  if (ms.has("focal")) {
    ctrl.camera.focal = scalar(ms, "focal", camera.focal, Rule::positive);
    ctrl_model_echo["focal"] = ctrl.camera.focal;
  }
  if (const auto nf = ms.get("features")) {
    ctrl.features = features(*nf, ms.at("features"), static_cast<int>(target.features.size()));
    json fs = json::array();
    for (const auto& p : ctrl.features) fs.push_back(jvec(p));
    ctrl_model_echo["features"] = fs;
  }
  {
    const Chain& a = robot;
    const Chain& b = ctrl.robot;
    bool same = a.dof() == b.dof() && a.base.p == b.base.p && a.base.R == b.base.R && a.tip == b.tip &&
                a.gravity == b.gravity && a.singularity_tol == b.singularity_tol;
    for (int i = 0; same && i < a.dof(); ++i) {
      const Joint &ja = a.joints[i], &jb = b.joints[i];
      same = ja.axis == jb.axis && ja.offset == jb.offset && ja.mass == jb.mass && ja.com == jb.com &&
             ja.inertia == jb.inertia;
    }
    model.same_robot = same;
  }

  // ---- simulation ---------------------------------------------------------------------
  const Section ss =
      child(top, "simulation", {"model", "t_end", "rtol", "atol", "output_dt", "method", "max_steps"});
  SimOptions& sim = model.sim;
  const std::string loop = choice(ss, "model", "B", {"A", "B"});
  sim.loop = loop == "A" ? LoopKind::A : LoopKind::B;
  sim.t_end = scalar(ss, "t_end", 3.0, Rule::positive);
  sim.rtol = scalar(ss, "rtol", 1e-8, Rule::rtol);
  sim.atol = scalar(ss, "atol", 1e-10, Rule::positive);
  sim.output_dt = scalar(ss, "output_dt", 1e-3, Rule::positive);
  if (!(sim.output_dt <= sim.t_end))
    fail(ss.at("output_dt"), "must be <= simulation.t_end (" + shortest(sim.t_end) + "), got " +
                                 show(*ss.get("output_dt")));
  const std::string method = choice(ss, "method", "bdf", {"bdf", "adams"});
  sim.method = method == "bdf" ? Method::bdf : Method::adams;
  sim.max_steps = integer(ss, "max_steps", 2000000, 1);

  // ---- excitation (certificate check 4) -----------------------------------------------
  const Section xs = child(top, "excitation", {"enabled", "seed", "sines", "f_min", "f_max", "amplitude_s",
                                               "amplitude_F", "amplitude_c", "amplitude_e"});
  Excitation& ex = model.ctrl.excitation;
  ex.enabled = boolean(xs, "enabled", false);
  ex.seed = static_cast<unsigned long long>(integer(xs, "seed", 1, 0));
  ex.sines = static_cast<int>(integer(xs, "sines", 3, 1));
  ex.f_min = scalar(xs, "f_min", 0.5, Rule::positive);
  ex.f_max = scalar(xs, "f_max", 5.0, Rule::positive);
  if (!(ex.f_max >= ex.f_min))
    fail(xs.at("f_max"), "must be >= excitation.f_min (" + shortest(ex.f_min) + "), got " + shortest(ex.f_max));
  ex.amp_s = scalar(xs, "amplitude_s", 1.0, Rule::nonneg);
  ex.amp_F = scalar(xs, "amplitude_F", 1.0, Rule::nonneg);
  ex.amp_c = scalar(xs, "amplitude_c", 0.05, Rule::nonneg);
  ex.amp_e = scalar(xs, "amplitude_e", 0.05, Rule::nonneg);
  ex.build(n);

  // ---- certificate tolerances ---------------------------------------------------------
  const Section ces = child(top, "certificate", {"closure_tol", "identity_tol", "identity_tol_loose", "floor",
                                                 "integral_tol", "convergence_tol"});
  CertificateOptions& cert = model.cert;
  cert.closure_tol = scalar(ces, "closure_tol", 1e-8, Rule::positive);
  cert.identity_tol = scalar(ces, "identity_tol", 1e-6, Rule::positive);
  cert.identity_tol_loose = scalar(ces, "identity_tol_loose", 1e-2, Rule::positive);
  cert.floor = scalar(ces, "floor", 1e-15, Rule::positive);
  cert.integral_tol = scalar(ces, "integral_tol", 1e-6, Rule::positive);
  cert.convergence_tol = scalar(ces, "convergence_tol", 1e-6, Rule::positive);

  // ---- tuning (MODEL.md §10; optional, echoed only when present) -----------------------
  TuningSpec& tun = model.tuning;
  json jtun;
  tun.present = top.has("tuning");
  if (tun.present) {
    const Section us = child(top, "tuning", {"free", "lower", "upper", "t_end", "w_c", "w_e", "w_lambda", "w_tau",
                                             "tau_max", "overshoot", "terminal_error", "c_req", "aggregate_p", "aggregate_window",
                                             "initial_conditions", "max_iterations", "tol", "rtol", "atol",
                                             "threads"});
    if (const auto nf = us.get("free")) {
      const std::vector<std::string> groups{"K_s", "k_F", "alpha", "K_c", "K_e"};
      if (!nf->IsSequence() || nf->size() < 1 || nf->size() > groups.size())
        fail(us.at("free"), "must be a list of 1 to 5 gain names (K_s, k_F, alpha, K_c, K_e), got " + show(*nf));
      tun.free.clear();
      for (std::size_t i = 0; i < nf->size(); ++i) {
        const YAML::Node g = (*nf)[i];
        if (!g.IsScalar() || std::find(groups.begin(), groups.end(), g.Scalar()) == groups.end())
          fail(idx(us.at("free"), i), "must be one of K_s, k_F, alpha, K_c, K_e, got " + show(g));
        if (std::find(tun.free.begin(), tun.free.end(), g.Scalar()) != tun.free.end())
          fail(idx(us.at("free"), i), "duplicate gain name, got " + g.Scalar());
        tun.free.push_back(g.Scalar());
      }
    }
    tun.lower = scalar(us, "lower", 0.5, Rule::positive);
    tun.upper = scalar(us, "upper", 500.0, Rule::positive);
    if (!(tun.upper > tun.lower))
      fail(us.at("upper"), "must be > tuning.lower (" + shortest(tun.lower) + "), got " + shortest(tun.upper));
    tun.t_end = scalar(us, "t_end", 1.0, Rule::positive);
    if (const auto nw = us.get("w_c")) {
      const auto v = numbers(*nw, us.at("w_c"), 6, 6, "a list of 6 numbers", Rule::nonneg);
      for (int i = 0; i < 6; ++i) tun.w_c(i) = v[i];
    }
    tun.w_e = scalar(us, "w_e", 1.0, Rule::nonneg);
    tun.w_lambda = scalar(us, "w_lambda", 1e-3, Rule::nonneg);
    tun.w_tau = scalar(us, "w_tau", 1e-4, Rule::nonneg);
    tun.tau_max = scalar(us, "tau_max", 400.0, Rule::nonneg);
    tun.overshoot = scalar(us, "overshoot", -1.0, Rule::any);
    tun.terminal_error = scalar(us, "terminal_error", -1.0, Rule::any);
    if (tun.terminal_error == 0)
      fail(us.at("terminal_error"), "must be > 0 (a bound) or negative (no constraint), got 0");
    tun.c_req = scalar(us, "c_req", -1.0, Rule::any);
    if (tun.c_req == 0 || tun.c_req > 1)
      fail(us.at("c_req"), "must be in (0, 1] (a level of E; 1 is the analytic bound of (11)) or negative (no "
                           "constraint), got " + shortest(tun.c_req));
    tun.aggregate_p = static_cast<int>(integer(us, "aggregate_p", 8, 1));
    tun.aggregate_window = scalar(us, "aggregate_window", 1e-4, Rule::positive);
    json jics = json::array();
    if (const auto nl = us.get("initial_conditions")) {
      if (!nl->IsSequence()) fail(us.at("initial_conditions"), "must be a list of {p_ee, xi_theta_ee | quat_ee}, got " + show(*nl));
      for (std::size_t i = 0; i < nl->size(); ++i) {
        const Section ic = section((*nl)[i], idx(us.at("initial_conditions"), i), {"p_ee", "xi_theta_ee", "quat_ee"});
        const Vec3d p = vec3(ic, "p_ee", Vec3d(0.53, -0.95, 0));
        const Rotation r = rotation(ic, "xi_theta_ee", "quat_ee", Vec3d(0, 0, std::numbers::pi / 4));
        tun.extra_g_ee.push_back(pose_from(p, r));
        json j;
        j["p_ee"] = jvec(p);
        r.echo(j, "xi_theta_ee", "quat_ee");
        jics.push_back(j);
      }
    }
    tun.max_iterations = static_cast<int>(integer(us, "max_iterations", 30, 0));
    tun.tol = scalar(us, "tol", 1e-6, Rule::positive);
    tun.rtol = scalar(us, "rtol", 1e-8, Rule::rtol);
    tun.atol = scalar(us, "atol", 1e-10, Rule::positive);
    tun.threads = static_cast<int>(integer(us, "threads", 0, 0));
    jtun = {{"free", tun.free},
            {"lower", tun.lower},
            {"upper", tun.upper},
            {"t_end", tun.t_end},
            {"w_c", jvec(tun.w_c)},
            {"w_e", tun.w_e},
            {"w_lambda", tun.w_lambda},
            {"w_tau", tun.w_tau},
            {"tau_max", tun.tau_max},
            {"overshoot", tun.overshoot},
            {"terminal_error", tun.terminal_error},
            {"c_req", tun.c_req},
            {"aggregate_p", tun.aggregate_p},
            {"aggregate_window", tun.aggregate_window},
            {"initial_conditions", jics},
            {"max_iterations", tun.max_iterations},
            {"tol", tun.tol},
            {"rtol", tun.rtol},
            {"atol", tun.atol},
            {"threads", tun.threads}};
  }

  // ---- initial ------------------------------------------------------------------------
  const bool model_a = sim.loop == LoopKind::A;
  const Section is = child(top, "initial", {"q", model_a ? "s" : "qd", "F_e", "p_ee", "xi_theta_ee", "quat_ee"},
                           {model_a ? "qd" : "s"},
                           model_a ? "only used by simulation.model B" : "only used by simulation.model A");
  InitialState& init = model.init;
  const std::string per_joint = "one per joint";
  if (const auto nq = is.get("q")) {
    init.q = joint_vector(*nq, is.at("q"), n, per_joint);
  } else if (n == kDefaultLinks) {
    init.q.resize(3);
    init.q << -std::numbers::pi / 2, std::numbers::pi / 2, std::numbers::pi / 2;
  } else {
    fail(is.at("q"), "must be given when the robot does not have 3 joints, got nothing");
  }
  init.qd = VecNd::Zero(n);
  init.s = VecNd::Zero(n);
  if (const auto v = is.get("qd")) init.qd = joint_vector(*v, is.at("qd"), n, per_joint);
  if (const auto v = is.get("s")) init.s = joint_vector(*v, is.at("s"), n, per_joint);
  init.F_e = scalar(is, "F_e", 0.0, Rule::any);
  const Vec3d p_ee = vec3(is, "p_ee", Vec3d(0.53, -0.95, 0));  // Fig. 6's caption (MODEL.md §11)
  const Rotation rot_ee = rotation(is, "xi_theta_ee", "quat_ee", Vec3d(0, 0, std::numbers::pi / 4));
  init.g_ee = pose_from(p_ee, rot_ee);

  // ---- the goal configuration and the force set point (MODEL.md §5) -----------------------
  // g_ho = g_wh⁻¹ g_wo = g_d  ⇒  g_wh_goal = g_wo g_d⁻¹; initial.q picks the elbow branch.
  const Pose<double> g_wh_goal = target.g_wo * ctrl.g_d.inverse();
  const auto [q_goal, ik_residual] = goal_configuration(ctrl.robot, g_wh_goal, init.q);
  if (!(ik_residual <= kIkResidualTol))
    fail(gs.at("p_d"), "the goal hand pose g_wo g_d^-1 is not reachable from initial.q (inverse kinematics residual " +
                           sig(ik_residual) + "), got " + show_values(p_d));
  const ConstraintGeometry<double> cg_goal =
      constraint_geometry<double>(ctrl.surface, forward_kinematics<double>(ctrl.robot, q_goal));
  if (!(cg_goal.grad_norm > kGradTol))
    fail(gs.at("p_d"), "the contact gradient |J_pos^T n| vanishes at the goal configuration (|grad phi| = " +
                           sig(cg_goal.grad_norm) + " m/rad), got " + show_values(p_d));
  ctrl.goal_grad_norm = cg_goal.grad_norm;
  if (force_in_newton) ctrl.lambda_d = f_n_d * ctrl.goal_grad_norm;

  // ---- consistency of the initial state with the contact ------------------------------------
  const ConstraintGeometry<double> cg0 =
      constraint_geometry<double>(model.plant.surface, forward_kinematics<double>(robot, init.q));
  if (model_a) {
    if (!(std::abs(cg0.phi) <= kConstraintTol))
      fail(is.at("q"), "must put the hand on the contact surface for simulation.model A (|phi(q0)| <= 1e-9 m), got "
                       "phi(q0) = " + sig(cg0.phi) + " m");
    const double res = cg0.J_phi.dot(init.s) + gains.alpha * init.F_e;
    if (!(std::abs(res) <= kConstraintTol))
      fail(is.at("s"), "must satisfy J_phi^T s = -alpha F_e for simulation.model A (to 1e-9), got J_phi^T s + "
                       "alpha F_e = " + sig(res));
  } else if (contact.kind == ContactParams::Kind::rigid && !(cg0.phi >= -kConstraintTol)) {
    fail(is.at("q"), "must not put the hand inside the rigid surface (phi(q0) >= -1e-9 m), got phi(q0) = " +
                         sig(cg0.phi) + " m");
  }

  // ---- the echo: the completed scenario in the input schema ---------------------------------
  json e;
  e["name"] = model.name;
  e["description"] = description;
  json jr;
  jr["kind"] = kind;
  if (planar) {
    jr["lengths"] = jvec(arm.lengths);
    jr["masses"] = jvec(arm.masses);
  } else {
    json js = json::array();
    for (const Joint& j : arm.joints)
      js.push_back({{"axis", jvec(j.axis)}, {"offset", jvec(j.offset)}, {"mass", j.mass}, {"com", jvec(j.com)},
                    {"inertia", jinertia(j.inertia)}});
    jr["joints"] = js;
    jr["tip"] = jvec(arm.tip);
  }
  json jb;
  jb["p"] = jvec(base_p);
  base_rot.echo(jb, "xi_theta", "quat");
  jr["base"] = jb;
  jr["gravity"] = jvec(robot.gravity);
  jr["singularity_tol"] = robot.singularity_tol;
  e["robot"] = jr;

  json jc;
  jc["p_wc"] = jvec(p_wc);
  rot_wc.echo(jc, "xi_theta_wc", "quat_wc");
  jc["focal"] = camera.focal;
  jc["z_min"] = camera.z_min;
  e["camera"] = jc;

  json jt;
  jt["p_wo"] = jvec(p_wo);
  rot_wo.echo(jt, "xi_theta_wo", "quat_wo");
  json jf = json::array();
  for (const auto& p : target.features) jf.push_back(jvec(p));
  jt["features"] = jf;
  e["target"] = jt;

  e["contact"] = {{"model", contact_model},
                  {"normal", jvec(surface.n)},
                  {"offset", surface.d},
                  {"baumgarte_zeta", contact.zeta},
                  {"baumgarte_omega", contact.omega_b},
                  {"restitution", contact.restitution},
                  {"impact_map", impact_map},
                  {"integrate_impulse", contact.integrate_impulse},
                  {"max_events", contact.max_events},
                  {"stiffness", contact.stiffness},
                  {"damping", contact.damping}};

  json jg;
  jg["K_s"] = jvec(gains.K_s);
  jg["k_F"] = gains.k_F;
  jg["alpha"] = gains.alpha;
  jg["K_c"] = jvec(gains.K_c);
  jg["K_e"] = jvec(gains.K_e);
  jg["lambda_d"] = ctrl.lambda_d;
  jg["p_d"] = jvec(p_d);
  rot_d.echo(jg, "xi_theta_d", "quat_d");
  jg["project_in_free_flight"] = ctrl.project_in_free_flight;
  jg["fault"] = fault;
  if (has_ctrl_model) jg["model"] = ctrl_model_echo;
  e["controller"] = jg;

  json ji;
  ji["q"] = jvec(init.q);
  if (model_a)
    ji["s"] = jvec(init.s);
  else
    ji["qd"] = jvec(init.qd);
  ji["F_e"] = init.F_e;
  ji["p_ee"] = jvec(p_ee);
  rot_ee.echo(ji, "xi_theta_ee", "quat_ee");
  e["initial"] = ji;

  e["simulation"] = {{"model", loop},         {"t_end", sim.t_end},   {"rtol", sim.rtol},
                     {"atol", sim.atol},      {"output_dt", sim.output_dt}, {"method", method},
                     {"max_steps", sim.max_steps}};

  e["excitation"] = {{"enabled", ex.enabled},       {"seed", ex.seed},         {"sines", ex.sines},
                     {"f_min", ex.f_min},           {"f_max", ex.f_max},       {"amplitude_s", ex.amp_s},
                     {"amplitude_F", ex.amp_F},     {"amplitude_c", ex.amp_c}, {"amplitude_e", ex.amp_e}};
  e["certificate"] = {{"closure_tol", cert.closure_tol},         {"identity_tol", cert.identity_tol},
                      {"identity_tol_loose", cert.identity_tol_loose}, {"floor", cert.floor},
                      {"integral_tol", cert.integral_tol},       {"convergence_tol", cert.convergence_tol}};

  if (tun.present) e["tuning"] = jtun;
  e["derived"] = {{"n_dof", n},
                  {"q_goal", jvec(q_goal)},
                  {"phi_goal", cg_goal.phi},
                  {"goal_grad_norm", ctrl.goal_grad_norm},
                  {"f_n_d_equivalent", ctrl.lambda_d / ctrl.goal_grad_norm},
                  {"phi_q0", cg0.phi},
                  {"same_robot", model.same_robot}};
  model.echo = e;
  return model;
}

}  // namespace

namespace {
void emit_json(YAML::Emitter& out, const json& j, bool flow) {
  switch (j.type()) {
    case json::value_t::object:
      out << YAML::BeginMap;
      for (const auto& [k, v] : j.items()) {
        out << YAML::Key << k << YAML::Value;
        emit_json(out, v, flow);
      }
      out << YAML::EndMap;
      break;
    case json::value_t::array: {
      bool scalars = true;
      for (const auto& v : j) scalars = scalars && !v.is_structured();
      if (scalars) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const auto& v : j) emit_json(out, v, flow || scalars);
      out << YAML::EndSeq;
      break;
    }
    case json::value_t::boolean:
      out << (j.get<bool>() ? "true" : "false");
      break;
    case json::value_t::number_float:
      out << shortest(j.get<double>());
      break;
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
      out << j.dump();
      break;
    case json::value_t::string:
      out << YAML::DoubleQuoted << j.get<std::string>();
      break;
    default:
      out << YAML::Null;
  }
}
}  // namespace

std::string scenario_yaml(const nlohmann::json& echo) {
  YAML::Emitter out;
  emit_json(out, echo, false);
  return std::string(out.c_str()) + "\n";
}

Model load_scenario_string(const std::string& yaml, const std::string& source_name) {
  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAll(yaml);
  } catch (const YAML::Exception& ex) {
    if (ex.mark.is_null()) throw ScenarioError(source_name + ": " + ex.msg);
    throw ScenarioError(source_name + ": line " + std::to_string(ex.mark.line + 1) + ", column " +
                        std::to_string(ex.mark.column + 1) + ": " + ex.msg);
  }
  if (docs.size() > 1)
    throw ScenarioError(source_name + ": (document): must hold one YAML document, got " + std::to_string(docs.size()));
  return Loader(source_name).build(docs.empty() ? YAML::Node() : docs.front());
}

Model load_scenario(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ScenarioError(path + ": cannot open file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ScenarioError(path + ": cannot read file");
  return load_scenario_string(text.str(), path);
}

}  // namespace vff
