// A scenario file as the analyses read it: the closed-loop Model (src/scenario) and the
// options of the analyses, the `certificate:` and `tuning:` sections, read by their own
// readers (certificate/options.hpp, tune/spec.hpp) through the loader's SectionReader.
// Every command of the CLI loads a scenario this way, so that a file's errors, defaults and
// echo do not depend on the command.
#pragma once

#include <string>

#include "certificate/options.hpp"
#include "scenario/scenario.hpp"
#include "tune/spec.hpp"

namespace vff {

/// One scenario file: the model and the analyses' options. `model.echo` holds every
/// section, the analyses' included (loading that echo gives the same Study).
struct Study {
  Model model;
  CertificateOptions cert;
  TuningSpec tuning;
};

/// Loads the scenario file at `path` with the analyses' sections (load_scenario's rules and
/// messages). Throws ScenarioError.
Study load_study(const std::string& path, Warnings* warnings = nullptr);

/// As load_study, from YAML text; `source_name` stands for the file (load_scenario_string).
Study load_study_string(const std::string& yaml, const std::string& source_name, Warnings* warnings = nullptr);

/// A Study's echo (possibly edited: apply_override) loaded again; `source_name` names the
/// edit in messages ("models/x.yaml with --rtol 0.5").
Study reload_study(const nlohmann::json& echo, const std::string& source_name);

}  // namespace vff
