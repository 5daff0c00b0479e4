#include "common/study.hpp"

#include <array>

namespace vff {
namespace {

/// The readers of the analyses' sections, storing into `s`.
std::array<SectionReader, 2> readers(Study& s) {
  return {SectionReader{"certificate",
                        [&s](const scenario::Reader& r, const scenario::Section& top, const Model&) {
                          return read_certificate_options(r, top, s.cert);
                        }},
          SectionReader{"tuning", [&s](const scenario::Reader& r, const scenario::Section& top, const Model& m) {
                          return read_tuning_spec(r, top, m, s.tuning);
                        }}};
}

}  // namespace

Study load_study(const std::string& path, Warnings* warnings) {
  Study s;
  const auto rs = readers(s);
  s.model = load_scenario(path, warnings, rs);
  return s;
}

Study load_study_string(const std::string& yaml, const std::string& source_name, Warnings* warnings) {
  Study s;
  const auto rs = readers(s);
  s.model = load_scenario_string(yaml, source_name, warnings, rs);
  return s;
}

Study reload_study(const nlohmann::json& echo, const std::string& source_name) {
  return load_study_string(echo.dump(), source_name);
}

}  // namespace vff
