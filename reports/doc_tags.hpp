// The machine-readable tags of README.md and docs/*.md (docs/contributing.md, "Numbers
// that cannot drift"), read by `vff findings`, which runs the commands they name and writes
// each tagged number again from what vff computes. Two kinds of HTML comment, each on one
// line and outside fenced code blocks:
//
//   <!-- vff:run NAME: ARGS -->
//       defines run NAME as `vff ARGS --out DIR`, run from the repository root. A token
//       `a.b.c=VALUE` in ARGS is not passed to vff: it sets key a.b.c of the scenario (the
//       first *.yaml token) to VALUE (JSON, else a string) in a copy that is run instead.
//   <!-- vff:check NAME FILE POINTER [OPTION...] -->
//       checks the number (or word) written just before the tag against the JSON value at
//       POINTER (RFC 6901) in DIR/FILE of run NAME. FILE `status` (no POINTER) is the exit status.
//       The written value is the last number between the previous tag on the line (or the
//       line's start) and this tag; if the output is a string, that text must end with it.
//       Options: `abs` (compare the magnitude), `scale=X` (output × X, e.g. 1e3 for mm),
//       `rel=X` (|out − page| ≤ X |page|), `tol=X` (|out − page| ≤ X). Without rel/tol the
//       output rounded to the written digits must give the written number (half a unit in
//       the last written place).
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace vff::doctags {

struct Run {
  std::string name, args, where;  ///< where: page:line of the definition
};

struct Check {
  std::string run, file, pointer, where, tag;
  std::string written;  ///< the text before the tag (its last number, or the word to match)
  std::size_t written_at = 0;  ///< offset of `written` in the page text
  bool magnitude = false;
  double scale = 1.0, rel = -1.0, tol = -1.0;
};

struct Page {
  std::map<std::string, Run> runs;
  std::vector<Check> checks;
  std::vector<std::string> errors;  ///< malformed tags, duplicate runs
};

inline std::vector<std::string> split_ws(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> v;
  for (std::string t; in >> t;) v.push_back(t);
  return v;
}

/// Replace U+2212 (the minus sign the pages use) by '-'.
inline std::string ascii_minus(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s.compare(i, 3, "\xE2\x88\x92") == 0) {
      out.push_back('-');
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

/// The last number written in `text` ("" if none).
inline std::string last_number(const std::string& text) {
  static const std::regex num(R"((-?[0-9]+(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?))");
  const std::string t = ascii_minus(text);
  std::string last;
  for (std::sregex_iterator it(t.begin(), t.end(), num), end; it != end; ++it) last = (*it)[1];
  return last;
}

/// Half a unit in the last written place of the number `s` ("0.2893" → 5e-5, "5e-13" → 5e-14).
inline double half_ulp(const std::string& s) {
  const size_t e = s.find_first_of("eE");
  const std::string mant = s.substr(0, e);
  const size_t dot = mant.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mant.size() - dot - 1);
  const int exponent = e == std::string::npos ? 0 : std::stoi(s.substr(e + 1));
  return 0.5 * std::pow(10.0, exponent - decimals);
}

/// Parse one tag body (between "vff:check" and "-->") into c; false with a message if malformed.
inline bool parse_check(const std::string& body, Check& c, std::string& error) {
  const auto tok = split_ws(body);
  if (tok.size() < 2) return error = "vff:check needs RUN FILE [POINTER]", false;
  c.run = tok[0];
  c.file = tok[1];
  size_t i = 2;
  if (c.file != "status") {
    if (tok.size() < 3 || tok[2].empty() || tok[2][0] != '/') return error = "vff:check needs a JSON pointer", false;
    c.pointer = tok[2];
    i = 3;
  }
  for (; i < tok.size(); ++i) {
    const std::string& o = tok[i];
    const size_t eq = o.find('=');
    const std::string key = o.substr(0, eq), val = eq == std::string::npos ? "" : o.substr(eq + 1);
    try {
      if (o == "abs")
        c.magnitude = true;
      else if (key == "scale" && !val.empty())
        c.scale = std::stod(val);
      else if (key == "rel" && !val.empty())
        c.rel = std::stod(val);
      else if (key == "tol" && !val.empty())
        c.tol = std::stod(val);
      else
        return error = "unknown option '" + o + "'", false;
    } catch (const std::exception&) {
      return error = "bad number in option '" + o + "'", false;
    }
  }
  return true;
}

/// Every vff:run and vff:check tag of one page (`name` for messages).
inline Page read_page(const std::string& text, const std::string& name) {
  Page p;
  std::istringstream in(text);
  int lineno = 0;
  bool fenced = false;  // inside a ``` block: examples, not tags
  std::size_t line_at = 0, next_line_at = 0;  // offsets of this line and the next in `text`
  for (std::string line; std::getline(in, line);) {
    line_at = next_line_at;
    next_line_at += line.size() + 1;
    ++lineno;
    const size_t first = line.find_first_not_of(' ');
    if (first != std::string::npos && line.compare(first, 3, "```") == 0) {
      fenced = !fenced;
      continue;
    }
    if (fenced) continue;
    const std::string where = name + ":" + std::to_string(lineno);
    size_t from = 0;  // start of the text that belongs to the next tag
    for (size_t open; (open = line.find("<!-- vff:", from)) != std::string::npos;) {
      const size_t close = line.find("-->", open);
      if (close == std::string::npos) {
        p.errors.push_back(where + ": unterminated vff tag");
        break;
      }
      const std::string tag = line.substr(open, close + 3 - open);
      const std::string inner = line.substr(open + 9, close - open - 9);
      if (inner.rfind("run ", 0) == 0) {
        const size_t colon = inner.find(':');
        Run r;
        r.name = colon == std::string::npos ? "" : split_ws(inner.substr(4, colon - 4)).at(0);
        r.args = colon == std::string::npos ? "" : inner.substr(colon + 1);
        r.where = where;
        if (r.name.empty() || split_ws(r.args).empty())
          p.errors.push_back(where + ": vff:run needs NAME: ARGS in " + tag);
        else if (!p.runs.emplace(r.name, r).second)
          p.errors.push_back(where + ": run '" + r.name + "' defined twice");
      } else if (inner.rfind("check ", 0) == 0) {
        Check c;
        c.where = where;
        c.tag = tag;
        c.written = line.substr(from, open - from);
        c.written_at = line_at + from;
        std::string err;
        if (parse_check(inner.substr(6), c, err))
          p.checks.push_back(c);
        else
          p.errors.push_back(where + ": " + err + " in " + tag);
      } else {
        p.errors.push_back(where + ": unknown vff tag " + tag);
      }
      from = close + 3;
    }
  }
  return p;
}

/// Compare the output value `out` with what the check's page says; "" if they agree, else why not.
inline std::string compare(const Check& c, const nlohmann::json& out) {
  if (out.is_string()) {
    std::string w = c.written;
    while (!w.empty() && (w.back() == ' ' || w.back() == '`')) w.pop_back();
    const std::string s = out.get<std::string>();
    if (w.size() >= s.size() && w.compare(w.size() - s.size(), s.size(), s) == 0) return "";
    return "the output is \"" + s + "\" but the page says \"" + w + "\"";
  }
  if (!out.is_number()) return "the output is " + out.dump() + ", not a number";
  const std::string num = last_number(c.written);
  if (num.empty()) return "no number written before the tag";
  const double page = std::stod(num);
  double v = out.get<double>() * c.scale;
  if (c.magnitude) v = std::abs(v);
  const double bound = c.rel >= 0 ? c.rel * std::abs(page) : c.tol >= 0 ? c.tol : half_ulp(num) * (1 + 1e-9);
  if (std::abs(v - page) <= bound) return "";
  std::ostringstream m;
  m.precision(10);
  m << "the page says " << num << " but the output gives " << v << " (allowed difference " << bound << ")";
  return m.str();
}

/// `v` written the way `num` is written: the same decimals in fixed notation ("0.2893"), the
/// same mantissa decimals in e-notation ("6.4e-11", the exponent without '+' or leading
/// zeros), and the page's minus sign (U+2212 if `num` uses it).
inline std::string format_like(const std::string& num, double v) {
  const std::string minus = "\xE2\x88\x92";
  const bool unicode = num.rfind(minus, 0) == 0;
  const std::string plain = ascii_minus(num);
  const size_t e = plain.find_first_of("eE");
  const std::string mant = plain.substr(0, e);
  const size_t dot = mant.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mant.size() - dot - 1);
  char buf[64];
  std::string out;
  if (e == std::string::npos) {
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    out = buf;
  } else {
    std::snprintf(buf, sizeof buf, "%.*e", decimals, v);
    out = buf;
    const size_t x = out.find('e');
    std::string exp = out.substr(x + 1);
    const bool neg = exp[0] == '-';
    exp = exp.substr(exp[0] == '-' || exp[0] == '+' ? 1 : 0);
    exp.erase(0, std::min(exp.find_first_not_of('0'), exp.size() - 1));
    out = out.substr(0, x) + plain[e] + (neg ? "-" : "") + exp;
  }
  if (out == "-0" || out.rfind("-0.", 0) == 0) {  // a rounded zero has no sign
    if (out.find_first_not_of("-0.") == std::string::npos) out.erase(0, 1);
  }
  if (unicode && !out.empty() && out[0] == '-') out = minus + out.substr(1);
  return out;
}

/// Where the number `compare` reads lies in the page: [begin, end) offsets in its text.
inline std::pair<std::size_t, std::size_t> number_span(const Check& c) {
  static const std::regex num("((?:-|\xE2\x88\x92)?[0-9]+(?:\\.[0-9]+)?(?:[eE][-+]?[0-9]+)?)");
  std::pair<std::size_t, std::size_t> span{std::string::npos, std::string::npos};
  for (std::sregex_iterator it(c.written.begin(), c.written.end(), num), end; it != end; ++it)
    span = {c.written_at + static_cast<std::size_t>(it->position(1)),
            c.written_at + static_cast<std::size_t>(it->position(1) + it->length(1))};
  return span;
}

/// A page written again from the outputs: every number whose check fails replaced by the
/// output's value (scaled, as magnitude, as the tag says) in the written format; a word or a
/// non-number that differs cannot be rewritten and is an error (the prose around it may say
/// something else).
struct Regenerated {
  std::string text;
  std::vector<std::string> changes;  ///< "page:line: old → new (tag)"
  std::vector<std::string> errors;
};

/// `values[i]` is the output of `checks[i]` (checks of `text`, in page order).
inline Regenerated regenerate(const std::string& text, const std::vector<Check>& checks,
                              const std::vector<nlohmann::json>& values) {
  Regenerated r;
  r.text = text;
  std::ptrdiff_t shift = 0;  // replacements so far change later offsets by this
  for (std::size_t i = 0; i < checks.size() && i < values.size(); ++i) {
    const Check& c = checks[i];
    const std::string why = compare(c, values[i]);
    if (why.empty()) continue;
    if (!values[i].is_number()) {
      r.errors.push_back(c.where + ": " + why + " (" + c.tag + ")");
      continue;
    }
    const auto [b, e] = number_span(c);
    if (b == std::string::npos) {
      r.errors.push_back(c.where + ": no number written before " + c.tag);
      continue;
    }
    double v = values[i].get<double>() * c.scale;
    if (c.magnitude) v = std::abs(v);
    const std::string old = text.substr(b, e - b), now = format_like(old, v);
    r.text.replace(static_cast<std::size_t>(static_cast<std::ptrdiff_t>(b) + shift), e - b, now);
    shift += static_cast<std::ptrdiff_t>(now.size()) - static_cast<std::ptrdiff_t>(old.size());
    r.changes.push_back(c.where + ": " + old + " -> " + now + " (" + c.run + " " + c.file + " " + c.pointer + ")");
  }
  return r;
}

}  // namespace vff::doctags
