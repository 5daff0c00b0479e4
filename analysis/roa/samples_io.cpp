// The samples.csv codec and its durable files (MODEL.md §9 sweeps): numbers with 17
// digits, RFC 4180 fields, complete-line reads, atomic rewrites, and the row checks that
// keep a file of another sweep from being resumed or merged.
#include "scenario/number.hpp"
#include "roa/samples_io.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace vff::roa {
namespace io {

const std::vector<std::string> kResultColumns = {"label", "reason", "t_converge_s", "V0", "E_ee0", "max_eR", "events"};

std::string dquote(const std::string& s) { return "\"" + s + "\""; }

bool valid_name(const std::string& s) {
  static const std::regex kName("^[A-Za-z_][A-Za-z0-9_.]*$");
  return std::regex_match(s, kName);
}

bool is_reserved(const std::string& s) {
  return s == "index" || std::find(kResultColumns.begin(), kResultColumns.end(), s) != kResultColumns.end();
}

/// A whole-string decimal (CSV fields), or nothing.
std::optional<double> parse_decimal(const std::string& s) {
  if (s.empty()) return std::nullopt;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;
  double v = 0;
  const auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e) return std::nullopt;
  return v;
}

/// Decimals or [-][a*]pi[/b], as scenario files write numbers (the one parser, scenario/number.hpp).
std::optional<double> parse_real(const std::string& s) { return parse_number(s); }

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t b = 0;
  for (;;) {
    const size_t e = s.find(sep, b);
    out.push_back(s.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) return out;
    b = e + 1;
  }
}

std::optional<std::int64_t> parse_int(const std::string& s) {
  std::int64_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

double parse_number_field(const std::string& s) {
  if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
  if (s == "inf") return std::numeric_limits<double>::infinity();
  if (s == "-inf") return -std::numeric_limits<double>::infinity();
  const auto v = parse_decimal(s);
  if (!v) throw std::invalid_argument("not a number: \"" + s + "\"");
  return *v;
}

std::string sample_row(std::int64_t index, const std::vector<double>& x, const SampleResult& r,
                       const std::vector<std::string>& extra_columns) {
  // Fields appended one by one, not concatenated: GCC 12 warns (-Wrestrict) on "," + temporary.
  std::string row = std::to_string(index);
  auto field = [&row](const std::string& f) {
    row += ',';
    row += f;
  };
  for (double v : x) field(detail::format_number(v));
  field(detail::csv_field(r.label));
  field(detail::csv_field(r.reason));
  for (double v : {r.t_converge, r.V0, r.E_ee0, r.max_eR}) field(detail::format_number(v));
  field(std::to_string(r.events));
  for (const auto& name : extra_columns) {
    const auto it = r.extra.find(name);
    field(detail::format_number(it == r.extra.end() ? std::numeric_limits<double>::quiet_NaN() : it->second));
  }
  row += '\n';
  return row;
}

std::string timing_row(std::int64_t index, double wall, int thread) {
  return std::to_string(index) + "," + detail::format_number(wall) + "," + std::to_string(thread) + "\n";
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open file for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Writes `text` to `path` atomically: a temporary file in the same directory, then rename.
void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error(tmp + ": cannot open file for writing");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fflush(f) == 0 &&
                  ::fsync(fileno(f)) == 0;
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(tmp + ": write failed");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path + ": cannot replace file: " + ec.message());
}

CsvRows read_rows(const std::string& path, const RowCheck& check) {
  CsvRows r;
  if (!std::filesystem::exists(path)) return r;
  r.exists = true;
  const std::string text = read_file(path);
  r.file_bytes = text.size();
  size_t b = 0, line_no = 0;
  while (b < text.size()) {
    const size_t e = text.find('\n', b);
    if (e == std::string::npos) break;  // torn last line
    ++line_no;
    const std::string line = text.substr(b, e - b);
    if (line_no == 1) {
      r.has_header = true;
      r.header = line;
    } else {
      const auto fields = split_csv(line);
      const auto idx = parse_int(fields[0]);
      if (!idx) throw std::invalid_argument(path + ": line " + std::to_string(line_no) + ": index must be an integer, got \"" + fields[0] + "\"");
      check(line_no, line, fields);
      r.rows.push_back({*idx, line + "\n"});
    }
    b = e + 1;
    r.valid_bytes = b;
  }
  return r;
}

/// Sorted by index, first occurrence kept.
std::vector<CsvRows::Row> sorted_unique(std::vector<CsvRows::Row> rows) {
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  rows.erase(std::unique(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index == b.index; }),
             rows.end());
  return rows;
}

bool is_sorted_unique(const std::vector<CsvRows::Row>& rows) {
  for (size_t i = 1; i < rows.size(); ++i)
    if (rows[i].index <= rows[i - 1].index) return false;
  return true;
}

std::string join_rows(const std::string& header, const std::vector<CsvRows::Row>& rows) {
  std::string out = header + "\n";
  for (const auto& r : rows) out += r.text;
  return out;
}

void check_unique(const std::string& path, size_t line_no, std::int64_t index, std::unordered_map<std::int64_t, size_t>& seen) {
  const auto [it, fresh] = seen.emplace(index, line_no);
  if (!fresh)
    throw std::invalid_argument(path + ": line " + std::to_string(line_no) + ": sample " + std::to_string(index) +
                                " again (first on line " + std::to_string(it->second) +
                                "): a samples.csv holds each sample once (rows of two runs mixed? remove the file or the line)");
}

/// A validator of samples.csv rows against the grid: column count, index in range (and in
/// the shard), axis values exactly as the grid writes them, numbers that parse.
RowCheck grid_row_check(const std::string& path, const std::vector<Axis>& axes, size_t n_columns, const Shard* shard) {
  auto seen = std::make_shared<std::unordered_map<std::int64_t, size_t>>();  // index -> line
  return [&path, &axes, n_columns, shard, seen](size_t line_no, const std::string&, const std::vector<std::string>& f) {
    auto bad = [&](const std::string& what) {
      throw std::invalid_argument(path + ": line " + std::to_string(line_no) + ": " + what +
                                  " (a file of another sweep? use another output or remove it)");
    };
    if (f.size() != n_columns)
      bad("expected " + std::to_string(n_columns) + " fields, got " + std::to_string(f.size()));
    const std::int64_t idx = *parse_int(f[0]);
    check_unique(path, line_no, idx, *seen);
    if (idx < 0 || idx >= grid_size(axes)) bad("index " + f[0] + " is not on the grid");
    if (shard && !shard->contains(idx))
      bad("index " + f[0] + " is not in shard " + std::to_string(shard->index) + "/" + std::to_string(shard->count));
    const auto x = grid_values(axes, idx);
    for (size_t a = 0; a < axes.size(); ++a)
      if (f[1 + a] != detail::format_number(x[a]))
        bad(axes[a].name + " = " + f[1 + a] + " is not the grid's value " + detail::format_number(x[a]) + " at index " + f[0]);
  };
}

Sample parse_sample(const std::vector<std::string>& f, const std::vector<Axis>& axes,
                    const std::vector<std::string>& extra_columns) {
  Sample s;
  s.index = *parse_int(f[0]);
  const size_t na = axes.size();
  for (size_t a = 0; a < na; ++a) s.x.push_back(parse_number_field(f[1 + a]));
  SampleResult& r = s.result;
  r.label = f[na + 1];
  r.reason = f[na + 2];
  r.t_converge = parse_number_field(f[na + 3]);
  r.V0 = parse_number_field(f[na + 4]);
  r.E_ee0 = parse_number_field(f[na + 5]);
  r.max_eR = parse_number_field(f[na + 6]);
  r.events = static_cast<int>(parse_int(f[na + 7]).value_or(0));
  for (size_t k = 0; k < extra_columns.size(); ++k) r.extra[extra_columns[k]] = parse_number_field(f[na + 8 + k]);
  return s;
}

/// Timing rows keyed by index (first occurrence), complete and well-formed lines only.
std::map<std::int64_t, std::string> read_timing(const std::string& path) {
  std::map<std::int64_t, std::string> out;
  if (!std::filesystem::exists(path)) return out;
  const CsvRows t = read_rows(path, [](size_t, const std::string&, const std::vector<std::string>&) {});
  if (!t.has_header || t.header != kTimingHeader) return out;  // not ours: it is only timing
  for (const auto& r : t.rows) out.emplace(r.index, r.text);
  return out;
}

}  // namespace io

namespace detail {

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
  return std::string(buf, ec == std::errc() ? p : buf);
}

std::string csv_field(const std::string& s) {
  std::string t = s;
  for (char& c : t)
    if (c == '\n' || c == '\r') c = ' ';
  if (t.find_first_of(",\"") == std::string::npos) return t;
  std::string q = "\"";
  for (char c : t) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace detail

}  // namespace vff::roa
