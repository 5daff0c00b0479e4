// The scenario loader's reading layer: YAML sections checked against their keys, values
// checked against their bounds, and the one-line error messages (scenario.hpp states their
// form). Internal to src/scenario: the section readers (sections.hpp) are built on it.
#pragma once

#include <filesystem>
#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "closed_loop/model.hpp"
#include "scenario/format.hpp"
#include "scenario/number.hpp"
#include "scenario/scenario.hpp"

namespace vff::scenario {

using json = nlohmann::json;
using Vec4d = Vec4<double>;

constexpr double kUnitTol = 1e-9;         ///< | |v| − 1 | for axes, normals, quaternions
constexpr double kInertiaTol = 1e-12;     ///< symmetry / PSD of a 3×3 inertia, relative to its size
constexpr double kCollinearTol = 1e-9;    ///< σ₂/σ₁ of the centred features: below is "on one line"
constexpr double kMaxBaumgarteOmega = 1e5;  ///< contact.baumgarte_omega [rad/s]
constexpr double kMaxStiffness = 1e9;     ///< contact.stiffness [N/m]
constexpr double kMaxDamping = 1e6;       ///< contact.damping [N s/m]
constexpr long kMaxInt = 2147483647;             ///< the largest value of an `int` key (2^31 - 1)
constexpr long kMaxExactInteger = 9007199254740992;  ///< 2^53: every integer up to it is a double
constexpr long kMaxSines = 1000;        ///< excitation.sines: each sinusoid costs every right-hand side
constexpr long kMaxAggregateP = 50;     ///< tuning.aggregate_p: (ratio)^(2p) finite for ratios up to 1000
constexpr long kMaxThreads = 1024;      ///< tuning.threads
constexpr std::size_t kMaxTreeNodes = 100000;  ///< YAML nodes of a scenario, aliases expanded (models/README.md)
constexpr std::size_t kMaxTreeDepth = 32;      ///< nesting levels of a scenario (it needs 8)

// ---------------------------------------------------------------------------------------
// The tree

/// What is wrong with a YAML tree, at which key path (`what` empty: nothing).
struct TreeError {
  std::string path, what;
};

/// Whether the YAML tree `root` can be walked: no alias that refers to a node containing it,
/// at most kMaxTreeDepth levels and kMaxTreeNodes nodes with every alias expanded where it
/// is used (the error names the top-level key for the size limits, the alias for a cycle).
/// `path` is the key of `root` ("" for a whole document). Checked before any other walk.
TreeError tree_error(const YAML::Node& root, const std::string& path);

/// The events yaml-cpp's parser may emit for one scenario text: a document of at most
/// kMaxTreeNodes nodes emits at most two per node (a collection's start and end).
constexpr std::size_t kMaxParseEvents = 2 * kMaxTreeNodes + 4;

/// Where yaml-cpp's parser, reading `yaml`, emits its (kMaxParseEvents + 1)-th event, if it
/// does: yaml-cpp 0.7 emits events without end on some malformed texts (tests/fuzz/crashes),
/// and `YAML::LoadAll` would allocate nodes until memory runs out. A parse error is thrown
/// as `YAML::Exception`, as `YAML::LoadAll` would throw it. Run before `YAML::LoadAll`.
std::optional<YAML::Mark> parse_event_overflow(const std::string& yaml);

// ---------------------------------------------------------------------------------------
// Text helpers

/// A list of numbers as a message shows it, "[a, b, c]" (shortest round-trip form).
template <class V> std::string show_values(const V& v) {
  std::string s = "[";
  for (int i = 0; i < static_cast<int>(v.size()); ++i) s += (i ? ", " : "") + shortest(v[i]);
  return s + "]";
}

/// The offending value as written (flow style, on one line, shortened if long).
std::string show(const YAML::Node& n);

/// "path.key" (or "key" at the top level) and "path[i]": the key paths of messages.
std::string sub(const std::string& path, const std::string& key);
std::string idx(const std::string& path, std::size_t i);

// ---------------------------------------------------------------------------------------
// JSON helpers for the echo

template <class V> json jvec(const V& v) {
  json a = json::array();
  for (int i = 0; i < static_cast<int>(v.size()); ++i) a.push_back(static_cast<double>(v[i]));
  return a;
}

/// An inertia as the echo writes it: its diagonal if it is diagonal, else its three rows.
json jinertia(const Mat3d& I);

/// A list of joints as the echo writes it (robot.joints, controller.model.joints).
json jjoints(const std::vector<Joint>& joints);

// ---------------------------------------------------------------------------------------
// Sections and values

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

/// A number and its text as written (messages quote the text).
struct Num {
  double v;
  std::string raw;  ///< as written
};

/// The bound a number is checked against; `rtol` is (0, kMaxRtol] (sim/hybrid.hpp).
enum class Rule { any, positive, nonneg, unit_interval, rtol };

/// Planar link data or chain joints, as the plant or the controller's copy has them.
struct ArmSpec {
  std::vector<double> lengths, masses;  // planar
  std::vector<Joint> joints;            // chain
  Vec3d tip = Vec3d::Zero();            // chain
};

/// The checks of one scenario file; every failure is a ScenarioError naming `source`.
class Reader {
 public:
  explicit Reader(std::string source, std::string base_dir = "") : src_(std::move(source)), dir_(std::move(base_dir)) {}
  const std::string& source() const { return src_; }
  /// A file named in the scenario, relative to the scenario file's directory (as written when
  /// absolute or when the scenario came from text: relative to the working directory).
  std::string resolve(const std::string& file) const {
    const std::filesystem::path f(file);
    if (f.is_absolute() || dir_.empty()) return f.lexically_normal().string();
    return (std::filesystem::path(dir_) / f).lexically_normal().string();
  }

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
        if (!(x.v > 0 && x.v <= kMaxRtol)) fail(path, "must be in (0, " + shortest(kMaxRtol) + "], got " + x.raw);
        break;
    }
    return x.v;
  }

  double scalar(const Section& s, const std::string& key, double def, Rule rule) const {
    const auto n = s.get(key);
    if (!n) return def;
    return check(number(*n, s.at(key)), rule, s.at(key));
  }

  /// An integer in [lo, hi]: a whole number in range, read exactly (hi <= kMaxExactInteger,
  /// so that every integer up to hi is a double); never converted out of range.
  /// A number in (0, hi], or [0, hi] if `zero_ok`: the keys whose large values only make the
  /// run stiff (gains, contact stiffness and damping, ω_b; models/README.md "Limits").
  double up_to(const Num& x, double hi, bool zero_ok, const std::string& path) const {
    check(x, zero_ok ? Rule::nonneg : Rule::positive, path);
    if (!(x.v <= hi)) fail(path, "must be <= " + shortest(hi) + " (models/README.md \"Limits\"), got " + x.raw);
    return x.v;
  }

  double scalar_up_to(const Section& s, const std::string& key, double def, double hi, bool zero_ok = false) const {
    const auto n = s.get(key);
    if (!n) return def;
    return up_to(number(*n, s.at(key)), hi, zero_ok, s.at(key));
  }

  long integer(const Section& s, const std::string& key, long def, long lo, long hi) const {
    const auto n = s.get(key);
    if (!n) return def;
    const Num x = number(*n, s.at(key));
    if (!(x.v == std::floor(x.v) && x.v >= static_cast<double>(lo)))
      fail(s.at(key), "must be an integer >= " + std::to_string(lo) + ", got " + x.raw);
    if (!(x.v <= static_cast<double>(hi))) fail(s.at(key), "must be an integer <= " + std::to_string(hi) + ", got " + x.raw);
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

  /// A gain: a scalar in (0, kMaxGain] broadcast to `count` entries or a list of `count` of them.
  /// `out` holds the default on entry (sized `count`) and is left alone if the key is absent.
  template <class V> void gain(const Section& s, const std::string& key, int count, V& out) const {
    const auto n = s.get(key);
    if (!n) return;
    if (n->IsScalar()) {
      out.setConstant(up_to(number(*n, s.at(key)), kMaxGain, false, s.at(key)));
      return;
    }
    const std::string c = std::to_string(count);
    if (!n->IsSequence() || n->size() != static_cast<std::size_t>(count))
      fail(s.at(key), "must be a number or a list of " + c + " numbers, got " + show(*n));
    for (int i = 0; i < count; ++i) {
      const std::string at = idx(s.at(key), static_cast<std::size_t>(i));
      out(i) = up_to(number((*n)[i], at), kMaxGain, false, at);
    }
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

  static Pose<double> pose_from(const Vec3d& p, const Rotation& r) {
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
      I = (0.5 * (I + I.transpose())).eval();  // exactly symmetric, as the dynamics assume (Chain)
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


 private:
  std::string src_;
  std::string dir_;
};

}  // namespace vff::scenario
