// The reading layer's text and echo helpers (reader.hpp).
#include "scenario/reader.hpp"

namespace vff::scenario {
namespace {

constexpr std::size_t kMaxShown = 160;  ///< longest offending value quoted in a message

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


}  // namespace

/// The offending value as written (flow style, on one line, shortened if long).
std::string show(const YAML::Node& n) {
  std::string s = show_node_full(n);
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
