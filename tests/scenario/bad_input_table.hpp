// The table of bad-input classes in models/README.md ("Bad input"), read by the tests that
// run each row: tests/scenario/test_bad_input.cpp (scenario files) and
// tests/cli/test_cli_bad_input.cpp (command lines, inputs starting with "vff ").
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "support/process.hpp"

namespace vff::test {

struct BadInputRow {
  std::string klass, input, outcome, message;  ///< cells without their backticks
};

/// `\n` and `\r` in a table cell as line ends.
inline std::string decode_line_ends(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size() && (s[i + 1] == 'n' || s[i + 1] == 'r')) {
      out += s[i + 1] == 'n' ? '\n' : '\r';
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

inline std::string strip_code(std::string c) {
  const auto b = c.find_first_not_of(' '), e = c.find_last_not_of(' ');
  c = b == std::string::npos ? "" : c.substr(b, e - b + 1);
  if (c.size() >= 2 && c.front() == '`' && c.back() == '`') c = c.substr(1, c.size() - 2);
  return c;
}

/// The rows after the `<!-- bad-input table -->` marker, up to the first line that is not a row.
inline std::vector<BadInputRow> bad_input_rows() {
  std::istringstream in(source_text("models/README.md"));
  std::vector<BadInputRow> rows;
  bool in_table = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "<!-- bad-input table -->") {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.empty() || line[0] != '|') break;
    std::vector<std::string> cells;
    std::size_t b = 1;
    for (std::size_t e; (e = line.find('|', b)) != std::string::npos; b = e + 1) cells.push_back(line.substr(b, e - b));
    if (cells.size() != 4 || strip_code(cells[0]) == "class" || strip_code(cells[0]).rfind("---", 0) == 0) continue;
    rows.push_back({strip_code(cells[0]), strip_code(cells[1]), strip_code(cells[2]), strip_code(cells[3])});
  }
  return rows;
}

}  // namespace vff::test
