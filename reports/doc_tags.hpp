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

/// `<!-- vff:output NAME LINES [width=W] -->` on the line before a fenced block: the block is
/// the run's stdout, lines LINES ("1-12,23-26": ranges, "…" written between two that do not
/// meet), each line longer than W characters (default 150) cut after its last "; " before W,
/// with "; …".
struct Output {
  std::string run, where, tag;
  std::vector<std::pair<int, int>> lines;  ///< 1-based inclusive ranges
  int width = 150;
  std::size_t begin = std::string::npos, end = std::string::npos;  ///< the block's content in the page text
};

struct Page {
  std::map<std::string, Run> runs;
  std::vector<Check> checks;
  std::vector<Output> outputs;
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

/// Parse a vff:output body (RUN LINES [width=W]) into o; false with a message if malformed.
inline bool parse_output(const std::string& body, Output& o, std::string& error) {
  const auto tok = split_ws(body);
  if (tok.size() < 2 || tok.size() > 3) return error = "vff:output needs RUN LINES [width=W]", false;
  o.run = tok[0];
  std::stringstream ranges(tok[1]);
  for (std::string r; std::getline(ranges, r, ',');) {
    const size_t dash = r.find('-');
    try {
      const int a = std::stoi(r.substr(0, dash)), b = dash == std::string::npos ? a : std::stoi(r.substr(dash + 1));
      if (a < 1 || b < a || (!o.lines.empty() && a <= o.lines.back().second)) return error = "bad line range '" + r + "'", false;
      o.lines.emplace_back(a, b);
    } catch (const std::exception&) {
      return error = "bad line range '" + r + "'", false;
    }
  }
  if (tok.size() == 3) {
    if (tok[2].rfind("width=", 0) != 0) return error = "unknown option '" + tok[2] + "'", false;
    try {
      o.width = std::stoi(tok[2].substr(6));
    } catch (const std::exception&) {
      return error = "bad number in option '" + tok[2] + "'", false;
    }
  }
  return true;
}

/// Characters (UTF-8 code points) of s.
inline std::size_t display_width(const std::string& s) {
  std::size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

/// The block a vff:output tag asks for, from the run's stdout `text`.
inline std::string output_block(const Output& o, const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::string out;
  int last = 0;
  for (const auto& [a, b] : o.lines) {
    if (last && a > last + 1) out += "\xE2\x80\xA6\n";  // …
    for (int i = a; i <= b && i <= static_cast<int>(lines.size()); ++i) {
      std::string l = lines[static_cast<std::size_t>(i - 1)];
      if (display_width(l) > static_cast<std::size_t>(o.width)) {
        std::size_t cut = std::string::npos;
        for (std::size_t at = l.find("; "); at != std::string::npos; at = l.find("; ", at + 1))
          if (display_width(l.substr(0, at)) < static_cast<std::size_t>(o.width)) cut = at;
        if (cut != std::string::npos) l = l.substr(0, cut) + "; \xE2\x80\xA6";
      }
      out += l + "\n";
    }
    last = b;
  }
  return out;
}

/// Every vff:run, vff:check and vff:output tag of one page (`name` for messages).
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
      if (!p.outputs.empty() && p.outputs.back().begin == std::string::npos && fenced)
        p.outputs.back().begin = next_line_at;  // the block's first line
      else if (!p.outputs.empty() && p.outputs.back().end == std::string::npos && !fenced)
        p.outputs.back().end = line_at;  // up to the closing fence
      continue;
    }
    if (!p.outputs.empty() && p.outputs.back().begin == std::string::npos && !line.empty() &&
        line.find("vff:output") == std::string::npos) {
      p.errors.push_back(p.outputs.back().where + ": a vff:output tag must stand on the line before a ``` block");
      p.outputs.back().begin = p.outputs.back().end = 0;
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
      } else if (inner.rfind("output ", 0) == 0) {
        Output o;
        o.where = where;
        o.tag = tag;
        std::string err;
        if (parse_output(inner.substr(7), o, err))
          p.outputs.push_back(o);
        else
          p.errors.push_back(where + ": " + err + " in " + tag);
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
  for (const Output& o : p.outputs) {
    if (o.begin == std::string::npos) p.errors.push_back(o.where + ": no ``` block after " + o.tag);
    else if (o.begin != 0 && o.end == std::string::npos) p.errors.push_back(o.where + ": the ``` block after " + o.tag + " is not closed");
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

/// `values[i]` is the output of `checks[i]` (checks of `text`, in page order); `stdouts[k]`
/// the stdout of the run of `outputs[k]`, whose block is written again from it.
inline Regenerated regenerate(const std::string& text, const std::vector<Check>& checks,
                              const std::vector<nlohmann::json>& values, const std::vector<Output>& outputs = {},
                              const std::vector<std::string>& stdouts = {}) {
  Regenerated r;
  struct Edit {
    std::size_t begin, end;
    std::string with;
  };
  std::vector<Edit> edits;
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
    edits.push_back({b, e, now});
    r.changes.push_back(c.where + ": " + old + " -> " + now + " (" + c.run + " " + c.file + " " + c.pointer + ")");
  }
  for (std::size_t k = 0; k < outputs.size() && k < stdouts.size(); ++k) {
    const Output& o = outputs[k];
    if (o.begin == std::string::npos || o.end == std::string::npos || o.end < o.begin) {
      r.errors.push_back(o.where + ": no ``` block after " + o.tag);
      continue;
    }
    const std::string now = output_block(o, stdouts[k]);
    if (text.compare(o.begin, o.end - o.begin, now) == 0) continue;
    edits.push_back({o.begin, o.end, now});
    r.changes.push_back(o.where + ": the output block of " + o.run + " (" + std::to_string(display_width(now)) +
                        " characters)");
  }
  std::sort(edits.begin(), edits.end(), [](const Edit& x, const Edit& y) { return x.begin > y.begin; });
  r.text = text;
  for (const Edit& e : edits) r.text.replace(e.begin, e.end - e.begin, e.with);  // from the end: offsets hold
  return r;
}

}  // namespace vff::doctags
