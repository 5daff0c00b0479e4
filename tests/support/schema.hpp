// Validate JSON documents against a JSON Schema with Debian's python3-jsonschema, one
// Python process for all documents.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <utility>
#include <vector>

#include "support/process.hpp"

namespace vff::test {

inline constexpr const char* kPython = "/usr/bin/python3";
inline constexpr int kSchemaNoModule = 4;         ///< validate_all()'s status without jsonschema
inline constexpr double kPythonTimeout = 20.0;    ///< [s]

// For each DOC.json the validator writes DOC.json.result, "VALID" or "INVALID" followed by
// one line per error with its JSON path. Exit 0, or 4 if jsonschema is missing; anything
// else is a crash.
inline constexpr const char* kValidator = R"py(
import json, sys
try:
    import jsonschema
except ImportError as e:
    print("jsonschema not importable:", e)
    sys.exit(4)
schema = json.load(open(sys.argv[1]))
cls = jsonschema.validators.validator_for(schema)
cls.check_schema(schema)
validator = cls(schema)
for path in sys.argv[2:]:
    errors = sorted(validator.iter_errors(json.load(open(path))), key=lambda e: list(map(str, e.absolute_path)))
    with open(path + ".result", "w") as out:
        out.write("INVALID\n" if errors else "VALID\n")
        for e in errors:
            out.write("invalid at /" + "/".join(map(str, e.absolute_path)) + ": " + e.message + "\n")
)py";

struct Validation {
  bool ran = false;    ///< the validator ran and wrote a result
  bool valid = false;
  std::string output;  ///< its result file (or what went wrong)
};

/// Validate every (tag, document) against the schema file in one Python run, working in
/// `dir` (validate.py, TAG.json, TAG.json.result, validate.out/err). Returns the process
/// status (kSchemaNoModule: no jsonschema; −1: did not start or timed out) and fills
/// `results` with one Validation per document.
inline int validate_all(const fs::path& dir, const std::string& schema,
                        const std::vector<std::pair<std::string, nlohmann::json>>& docs,
                        std::vector<Validation>& results) {
  const fs::path script = dir / "validate.py";
  write_file(script, kValidator);
  std::vector<std::string> argv = {kPython, script.string(), schema};
  for (const auto& [tag, doc] : docs) {
    write_file(dir / (tag + ".json"), doc.dump(2));
    argv.push_back((dir / (tag + ".json")).string());
  }
  const ProcResult r = run(argv, dir / "validate.out", dir / "validate.err", kPythonTimeout);
  results.clear();
  for (const auto& [tag, doc] : docs) {
    Validation v;
    const fs::path res = dir / (tag + ".json.result");
    v.ran = fs::exists(res);
    v.output = v.ran ? read_file(res) : read_file(dir / "validate.out") + read_file(dir / "validate.err");
    v.valid = v.output.rfind("VALID\n", 0) == 0;
    results.push_back(v);
  }
  return r.started && !r.timed_out ? r.status : -1;
}

}  // namespace vff::test
