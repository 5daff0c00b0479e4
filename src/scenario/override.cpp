// apply_override (scenario.hpp): one way to change a key of a loaded scenario.
//
// The override edits the echo, not the Model: the echo is the completed scenario in the
// input schema, so loading it again checks the new value exactly as a key in the file (its
// bounds, its interplay with other keys, the goal configuration) and rebuilds every derived
// quantity. Three parsers did this before (the command-line flags, `roa sweep --compare`,
// `certify --excite`), each with its own number syntax and its own checks; --excite set the
// Model's fields and patched the echo by hand.
#include <yaml-cpp/yaml.h>

#include "scenario/reader.hpp"
#include "scenario/scenario.hpp"

namespace vff {
namespace {

using json = nlohmann::json;

/// A YAML value as the echo holds an input value: scalars as their text (the loader reads
/// numbers, booleans and names from the text, whatever JSON type carries it).
json to_json(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      return n.Scalar();
    case YAML::NodeType::Sequence: {
      json a = json::array();
      for (const auto& v : n) a.push_back(to_json(v));
      return a;
    }
    case YAML::NodeType::Map: {
      json o = json::object();
      for (const auto& kv : n) o[kv.first.as<std::string>()] = to_json(kv.second);
      return o;
    }
    default:
      return nullptr;
  }
}

}  // namespace

void apply_override(json& echo, const std::string& key, const std::string& value) {
  auto fail = [&](const std::string& path, const std::string& what) {
    throw ScenarioError(path + ": " + what + ", got " + (value.empty() ? std::string("\"\"") : value));
  };
  if (key.empty()) fail("(key)", "must be a dotted key path such as simulation.rtol");
  json* node = &echo;
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    const std::string path = key.substr(0, dot);
    if (part.empty()) fail(key, "must be a dotted key path such as simulation.rtol");
    if (node == &echo && part == "derived") fail(path, "output only (written by the echo), cannot be set");
    if (!node->is_object() || !node->contains(part)) fail(path, "unknown key (not in the completed scenario)");
    node = &(*node)[part];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  YAML::Node v;
  try {
    v = YAML::Load(value);
  } catch (const YAML::Exception& ex) {
    fail(key, "must be a YAML value (" + ex.msg + ")");
  }
  // to_json walks the value: a cyclic alias or an alias bomb must not reach it.
  if (const scenario::TreeError e = scenario::tree_error(v, key); !e.what.empty()) fail(e.path, e.what);
  *node = to_json(v);
  if (key == "simulation.model" && echo.contains("initial") && node->is_string())
    echo["initial"].erase(*node == "A" ? "qd" : "s");  // the other loop's initial velocity key
}

}  // namespace vff
