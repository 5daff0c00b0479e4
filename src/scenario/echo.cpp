// The YAML emitter of scenario echoes (scenario.hpp scenario_yaml): JSON → YAML that the
// loader reads back to the same echo. Lists of scalars are written in flow style, numbers in
// shortest round-trip form, strings double-quoted.
#include <filesystem>
#include <yaml-cpp/yaml.h>

#include "scenario/format.hpp"
#include "scenario/scenario.hpp"

namespace vff {
namespace {

using json = nlohmann::json;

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

nlohmann::json echo_relative_to(nlohmann::json echo, const std::string& dir) {
  namespace fs = std::filesystem;
  const nlohmann::json::json_pointer urdf("/robot/urdf");
  if (echo.contains(urdf) && echo[urdf].is_string()) {
    const fs::path file = fs::absolute(echo[urdf].get<std::string>()).lexically_normal();
    echo[urdf] = file.lexically_relative(fs::absolute(dir).lexically_normal()).string();
  }
  return echo;
}

}  // namespace vff
