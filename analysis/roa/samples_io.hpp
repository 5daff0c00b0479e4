// Internal to analysis/roa: the samples.csv codec and durable-file helpers shared by the
// grid parser, the sweep engine and the merge. Not an API.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "roa/grid.hpp"
#include "scenario/number.hpp"
#include "roa/samples.hpp"

namespace vff::roa::io {

inline constexpr const char* kTimingHeader = "index,wall_time_s,thread";
/// The result columns of samples.csv, after index and the axes.
extern const std::vector<std::string> kResultColumns;

std::string dquote(const std::string& s);
/// Letters, digits, '_' and '.', not starting with a digit or '.'.
bool valid_name(const std::string& s);
/// "index" or a result column.
bool is_reserved(const std::string& s);
/// A whole-string decimal, or std::nullopt.
std::optional<double> parse_decimal(const std::string& s);
/// Decimals or [-][a*]pi[/b], as scenario files write numbers; finite values only.
std::optional<double> parse_real(const std::string& s);
std::vector<std::string> split(const std::string& s, char sep);
using vff::split_csv;  // scenario/number.hpp
std::optional<std::int64_t> parse_int(const std::string& s);
/// A number field as format_number writes it ("nan", "inf", "-inf" included).
/// \throws std::invalid_argument for anything else
double parse_number_field(const std::string& s);

/// One samples.csv row (with '\n') and one timing row.
std::string sample_row(std::int64_t index, const std::vector<double>& x, const SampleResult& r,
                       const std::vector<std::string>& extra_columns);
std::string timing_row(std::int64_t index, double wall, int thread);

std::string read_file(const std::string& path);
/// Writes `text` to `path` atomically: a temporary file in the same directory, then rename.
void write_atomically(const std::string& path, const std::string& text);

/// The rows of a CSV file: complete lines only (a torn last line, without its '\n', is
/// dropped), keyed by the integer of the first field.
struct CsvRows {
  bool exists = false;
  bool has_header = false;   ///< a complete first line
  std::string header;        ///< without '\n'
  struct Row { std::int64_t index; std::string text; };  ///< text with '\n'
  std::vector<Row> rows;     ///< in file order
  size_t valid_bytes = 0;    ///< bytes up to the end of the last complete line
  size_t file_bytes = 0;
};
/// check(line_number, line, fields) validates each complete row (throws to reject).
using RowCheck = std::function<void(size_t, const std::string&, const std::vector<std::string>&)>;
CsvRows read_rows(const std::string& path, const RowCheck& check);
/// Sorted by index, first occurrence kept.
std::vector<CsvRows::Row> sorted_unique(std::vector<CsvRows::Row> rows);
bool is_sorted_unique(const std::vector<CsvRows::Row>& rows);
std::string join_rows(const std::string& header, const std::vector<CsvRows::Row>& rows);

/// Throws std::invalid_argument naming path and line if `index` is in `seen` (index -> line
/// number), else records it: a samples.csv holds each sample once.
void check_unique(const std::string& path, size_t line_no, std::int64_t index, std::unordered_map<std::int64_t, size_t>& seen);
/// A validator of samples.csv rows against the grid: column count, index in range (and in
/// the shard, if not null), axis values exactly as the grid writes them, each index once.
RowCheck grid_row_check(const std::string& path, const std::vector<Axis>& axes, size_t n_columns, const Shard* shard);
/// A samples.csv row's fields as a Sample. \pre the row passed grid_row_check
Sample parse_sample(const std::vector<std::string>& f, const std::vector<Axis>& axes,
                    const std::vector<std::string>& extra_columns);
/// Timing rows keyed by index (first occurrence), complete and well-formed lines only.
std::map<std::int64_t, std::string> read_timing(const std::string& path);

}  // namespace vff::roa::io
