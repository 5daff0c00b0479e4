// Scenario options shared by the subcommands, and their validation through the loader.
//
// The flags carry text: each is one apply_override of its key, checked when the echo is
// loaded again, so a flag's bounds are the key's (models/README.md), written once in the loader.
#include <cmath>
#include <cstdio>

#include "commands.hpp"
#include "output.hpp"
#include "roa/cluster.hpp"
#include "scenario/format.hpp"
#include "scenario/number.hpp"
#include "common/study.hpp"
#include "scenario/scenario.hpp"

namespace vff::cli {

CLI::Validator number_in(double lo, double hi, bool lo_open, bool integer) {
  const auto show = [integer](double x) {
    return integer && std::abs(x) < 9.007199254740992e15 ? std::to_string(static_cast<long long>(x)) : shortest(x);
  };
  const std::string range = std::isinf(hi) ? std::string(lo_open ? "> " : ">= ") + show(lo)
                                            : (lo_open ? "(" : "[") + show(lo) + ", " + show(hi) + "]";
  const std::string what = integer ? "an integer" : "a number";
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        const auto v = parse_number(s);
        if (!v || (integer && *v != std::floor(*v)))
          return "must be " + what + (std::isinf(hi) ? " " : " in ") + range + ", got " + s;
        if (!(lo_open ? *v > lo : *v >= lo) || !(*v <= hi))
          return std::string(std::isinf(hi) ? "must be " : "must be in ") + range + ", got " + s;
        return "";
      },
      (integer ? "INT " : "NUMBER ") + range);
}

double flag_number(const std::string& s) { return parse_number(s).value(); }

void prepare_out(const std::string& dir) { reports::prepare_output_directory(dir); }

void add_output_options(CLI::App& sub, OutputArgs& a, const std::string& files, bool trajectory) {
  std::string help = "formats of ";
  help += files;
  help += ": ";
  help += reports::kFormatHelp;
  sub.add_option("--format", a.formats, help)
      ->delimiter(',')
      ->check(CLI::IsMember({"csv", "mat", "h5"}))
      ->capture_default_str();
  if (trajectory)
    sub.add_option("--csv-events", a.csv_events,
                   "inline: trajectory.csv holds both rows at an event time (told apart by event_side); separate: "
                   "only rows with event_side >= 0 (t strictly increasing), both rows in events.csv")
        ->check(CLI::IsMember({"inline", "separate"}))
        ->capture_default_str();
}

std::string list_files(const std::vector<std::string>& files) {
  std::string s;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (i) s += i + 1 == files.size() ? " and " : ", ";
    s += files[i];
  }
  return s;
}

void add_progress_option(CLI::App& sub, std::string& target, const std::string& what) {
  target = "auto";
  std::string desc = "progress on stderr (";  // appended: GCC 12 warns (-Wrestrict) on "literal" + std::string
  desc += what;
  desc += "): auto and on, a line redrawn on a terminal, plain lines otherwise; off, nothing";
  sub.add_option("--progress", target, desc)
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
}

ProgressMode progress_mode(const std::string& flag) {
  if (!roa::cluster::is_master()) return ProgressMode::off;
  return parse_progress_mode(flag).value_or(ProgressMode::automatic);
}

void add_scenario_options(CLI::App& sub, ScenarioArgs& a) {
  sub.add_option("scenario", a.scenario, "scenario YAML file")->required()->check(CLI::ExistingFile);
  sub.add_option("--model", a.model, "closed loop: A (the paper's (27)+(33)) or B (physical)");
  sub.add_option("--t-end", a.t_end, "horizon [s], > 0");
  sub.add_option("--rtol", a.rtol, "relative tolerance, in (0, 0.01]");
  sub.add_option("--atol", a.atol, "absolute tolerance, > 0");
  sub.add_option("--method", a.method, "bdf or adams");
}

void require_paper_world(const Model& m, const char* command, bool camera) {
  if (m.plant.target.motion.moving())
    throw ScenarioError(m.source + ": target.motion: " + command +
                        " assumes a static target (the paper's w = 0); vff simulate and vff certify run a moving one");
  const CameraSampling& cs = m.plant.camera.sampling;
  if (camera && !cs.ideal())  // noise, lost frames and jitter need frames (the loader checks)
    throw ScenarioError(m.source + ": camera." + (cs.sampled() ? "rate" : "latency") + ": " + command +
                        " assumes the paper's continuous camera without latency or noise; vff simulate and vff "
                        "certify run a sampled one");
}

Study load_with_overrides(const ScenarioArgs& a) {
  Warnings warnings;
  Study st = load_study(a.scenario, &warnings);
  for (const std::string& w : warnings) std::fprintf(stderr, "vff: %s\n", w.c_str());
  const std::pair<const char*, const std::string*> flags[] = {{"model", &a.model},
                                                              {"t_end", &a.t_end},
                                                              {"rtol", &a.rtol},
                                                              {"atol", &a.atol},
                                                              {"method", &a.method},
                                                              {"output_dt", &a.output_dt}};
  nlohmann::json e = st.model.echo;
  std::string given;
  for (const auto& [key, value] : flags) {
    if (value->empty()) continue;
    std::string flag = std::string("--") + key;
    for (char& c : flag)
      if (c == '_') c = '-';  // --t-end, --output-dt
    apply_override(e, std::string("simulation.") + key, *value);
    given += " " + flag + " " + *value;
  }
  if (given.empty()) return st;
  Study out = reload_study(e, a.scenario + " with" + given);
  out.model.source = a.scenario;
  return out;
}

}  // namespace vff::cli
