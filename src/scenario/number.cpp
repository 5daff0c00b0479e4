// One number parser for every input of vff (see number.hpp for the syntax).
//
// There used to be two, here and in the ROA sweep's axis parser: the sweep's did not drop
// blanks at the ends and let from_chars decide what a decimal was (so `+-3` read as −3).
// The rule kept is the scenario loader's, which models/README.md documents: the syntax is a
// regular expression, and from_chars only converts text the expression has accepted.
#include "scenario/number.hpp"

#include <charconv>
#include <cmath>
#include <numbers>
#include <regex>
#include <string>

namespace vff {
namespace {

/// An unsigned decimal as matched by kNum below (leading '+' allowed), converted exactly.
std::optional<double> decimal(const std::string& s) {
  std::string t = s;
  if (!t.empty() && t[0] == '+') t.erase(0, 1);
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace

std::optional<double> parse_number(std::string_view text) {
  const auto b = text.find_first_not_of(" \t");
  const auto e = text.find_last_not_of(" \t");
  if (b == std::string_view::npos) return std::nullopt;
  const std::string s(text.substr(b, e - b + 1));
  static const std::string kNum = R"((?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)";
  static const std::regex kDecimal("^[+-]?" + kNum + "$");
  static const std::regex kPi("^(-)?\\s*(?:(" + kNum + ")\\s*\\*\\s*)?pi(?:\\s*/\\s*(" + kNum + "))?$");
  if (std::regex_match(s, kDecimal)) return decimal(s);
  std::smatch m;
  if (!std::regex_match(s, m, kPi)) return std::nullopt;
  double v = std::numbers::pi;
  if (m[2].matched) {
    const auto a = decimal(m[2].str());
    if (!a) return std::nullopt;
    v = *a * v;
  }
  if (m[3].matched) {
    const auto d = decimal(m[3].str());
    if (!d || *d == 0) return std::nullopt;
    v = v / *d;
  }
  if (m[1].matched) v = -v;
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool in_quotes = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') { cur += '"'; ++i; }
      else if (c == '"') in_quotes = false;
      else cur += c;
    } else if (c == '"') {
      in_quotes = true;
    } else if (c == ',') {
      out.push_back(std::move(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(std::move(cur));
  return out;
}

}  // namespace vff
