// samples.csv as a file: its header, reading it back, and merging shards (MODEL.md §9).
#include "roa/samples.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <unordered_map>

#include "roa/samples_io.hpp"

namespace vff::roa {

using namespace io;

std::string samples_header(const std::vector<Axis>& axes, const std::vector<std::string>& extra_columns) {
  std::string h = "index";
  for (const Axis& a : axes) h += "," + a.name;
  for (const auto& c : kResultColumns) h += "," + c;
  for (const auto& c : extra_columns) h += "," + c;
  return h;
}

std::string timing_path_for(const std::string& csv_path) {
  std::filesystem::path p(csv_path);
  const std::string stem = p.extension() == ".csv" ? p.stem().string() : p.filename().string();
  return (p.parent_path() / (stem + "_timing.csv")).string();
}

std::vector<Sample> read_samples(const std::string& csv_path, const std::vector<Axis>& axes,
                                 const std::vector<std::string>& extra_columns) {
  if (auto m = validate_axes(axes); !m.empty()) throw std::invalid_argument(csv_path + ": " + m);
  const std::string header = samples_header(axes, extra_columns);
  const size_t n_columns = 1 + axes.size() + kResultColumns.size() + extra_columns.size();
  const CsvRows rows = read_rows(csv_path, grid_row_check(csv_path, axes, n_columns, nullptr));
  if (!rows.exists) throw std::invalid_argument(csv_path + ": cannot open file");
  if (!rows.has_header || rows.header != header)
    throw std::invalid_argument(csv_path + ": header is \"" + rows.header + "\", expected \"" + header + "\"");
  std::vector<Sample> out;
  for (const auto& r : sorted_unique(rows.rows))
    out.push_back(parse_sample(split_csv(r.text.substr(0, r.text.size() - 1)), axes, extra_columns));
  const auto timing = read_timing(timing_path_for(csv_path));
  for (Sample& s : out) {
    const auto it = timing.find(s.index);
    if (it == timing.end()) continue;
    const auto f = split_csv(it->second.substr(0, it->second.size() - 1));
    if (f.size() >= 2) s.result.wall_time_s = parse_number_field(f[1]);
  }
  return out;
}

MergeResult merge_shards(const std::vector<std::string>& csvs, const std::string& out_csv, const std::vector<Axis>& axes) {
  if (csvs.empty()) throw std::invalid_argument("merge: no input files");
  if (!axes.empty())
    if (auto m = validate_axes(axes); !m.empty()) throw std::invalid_argument("merge: " + m);
  const std::string axes_header = axes.empty() ? "" : samples_header(axes);
  std::string header;
  std::map<std::int64_t, std::string> rows;
  std::map<std::int64_t, std::string> timing;
  bool any_timing = false;
  MergeResult res;
  for (const std::string& path : csvs) {
    // Header first (the row check needs the column count), then the rows.
    std::string first;
    {
      std::ifstream in(path, std::ios::binary);
      if (!in) throw std::invalid_argument("merge: " + path + ": cannot open file");
      std::getline(in, first);
    }
    if (header.empty()) {
      header = first;
      if (!axes.empty() && header != axes_header && header.rfind(axes_header + ",", 0) != 0)
        throw std::invalid_argument("merge: " + path + ": header \"" + header + "\" is not that of a sweep over these axes (\"" +
                                    axes_header + "\")");
    } else if (first != header) {
      throw std::invalid_argument("merge: " + path + ": header \"" + first + "\" differs from \"" + header + "\" of " + csvs[0]);
    }
    const size_t n_columns = split_csv(header).size();
    std::unordered_map<std::int64_t, size_t> seen;
    const CsvRows in = axes.empty()
        ? read_rows(path,
                    [&](size_t line_no, const std::string&, const std::vector<std::string>& f) {
                      check_unique(path, line_no, *parse_int(f[0]), seen);
                      if (f.size() != n_columns)
                        throw std::invalid_argument("merge: " + path + ": line " + std::to_string(line_no) + ": expected " +
                                                    std::to_string(n_columns) + " fields, got " + std::to_string(f.size()));
                    })
        : read_rows(path, grid_row_check(path, axes, n_columns, nullptr));
    for (const auto& r : in.rows) {
      const auto [it, inserted] = rows.emplace(r.index, r.text);
      if (inserted) continue;
      if (it->second != r.text)
        throw std::invalid_argument("merge: " + path + ": sample " + std::to_string(r.index) +
                                    " differs from an earlier input's row (inputs of different sweeps?)");
      ++res.duplicates;
    }
    const std::string tpath = timing_path_for(path);
    if (std::filesystem::exists(tpath)) {
      any_timing = true;
      for (auto& [idx, line] : read_timing(tpath)) timing.emplace(idx, line);
    }
  }
  std::string text = header + "\n";
  for (const auto& [idx, line] : rows) text += line;
  write_atomically(out_csv, text);
  if (any_timing) {
    std::string t = std::string(kTimingHeader) + "\n";
    for (const auto& [idx, line] : timing)
      if (rows.count(idx)) t += line;
    write_atomically(timing_path_for(out_csv), t);
  }
  res.rows = static_cast<std::int64_t>(rows.size());
  if (!axes.empty()) res.missing = grid_size(axes) - res.rows;
  res.message = "merged " + std::to_string(csvs.size()) + " files into " + out_csv + ": " + std::to_string(res.rows) + " rows" +
                (res.duplicates ? ", " + std::to_string(res.duplicates) + " duplicates dropped" : "") +
                (res.missing > 0 ? ", " + std::to_string(res.missing) + " samples missing" : "");
  return res;
}

}  // namespace vff::roa
