// The reading layer's text and echo helpers (reader.hpp).
#include "scenario/reader.hpp"

namespace vff::scenario {
namespace {

constexpr std::size_t kMaxShown = 160;  ///< longest offending value quoted in a message

/// Appends `n` in flow style to `s`, stopping once `s` is longer than kMaxShown or the
/// walk is kMaxTreeDepth deep: the printer stays bounded whatever the node is (a cyclic
/// alias, an alias bomb), and a message needs only the value's first kMaxShown characters.
void show_node(const YAML::Node& n, std::string& s, std::size_t depth) {
  if (s.size() > kMaxShown) return;
  if (depth >= kMaxTreeDepth) {
    s += "...";
    return;
  }
  switch (n.Type()) {
    case YAML::NodeType::Null:
      s += "null";
      return;
    case YAML::NodeType::Scalar:
      s += n.Scalar().empty() ? "\"\"" : n.Scalar().substr(0, kMaxShown + 1);
      return;
    case YAML::NodeType::Sequence: {
      s += "[";
      bool first = true;
      for (auto it = n.begin(); it != n.end() && s.size() <= kMaxShown; ++it) {
        if (!first) s += ", ";
        show_node(*it, s, depth + 1);
        first = false;
      }
      s += "]";
      return;
    }
    case YAML::NodeType::Map: {
      s += "{";
      bool first = true;
      for (auto it = n.begin(); it != n.end() && s.size() <= kMaxShown; ++it) {
        if (!first) s += ", ";
        show_node(it->first, s, depth + 1);
        s += ": ";
        show_node(it->second, s, depth + 1);
        first = false;
      }
      s += "}";
      return;
    }
    default:
      s += "nothing";
  }
}

}  // namespace

/// The offending value as written (flow style, on one line, shortened if long).
std::string show(const YAML::Node& n) {
  std::string s;
  show_node(n, s, 0);
  if (s.size() > kMaxShown) s = s.substr(0, kMaxShown - 3) + "...";
  return s;
}

std::string sub(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
std::string idx(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

json jinertia(const Mat3d& I) {
  const bool diagonal = I(0, 1) == 0 && I(0, 2) == 0 && I(1, 0) == 0 && I(1, 2) == 0 && I(2, 0) == 0 && I(2, 1) == 0;
  if (diagonal) return jvec(Vec3d(I.diagonal()));
  json a = json::array();
  for (int r = 0; r < 3; ++r) a.push_back(jvec(Vec3d(I.row(r).transpose())));
  return a;
}

json jjoints(const std::vector<Joint>& joints) {
  json js = json::array();
  for (const Joint& j : joints)
    js.push_back({{"axis", jvec(j.axis)}, {"offset", jvec(j.offset)}, {"mass", j.mass}, {"com", jvec(j.com)},
                  {"inertia", jinertia(j.inertia)}});
  return js;
}

}  // namespace vff::scenario
