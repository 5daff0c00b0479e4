#include "table.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "output.hpp"

namespace vff::reports {

namespace {
/// One CSV row built in memory and written with one fwrite: a number as printf's `%.17g`
/// writes it (std::to_chars with a precision is specified to give the same characters, and
/// is several times faster), an integer, a string, or an empty field.
class CsvRow {
 public:
  void number(double v) {
    separate();
    if (std::isnan(v)) return;  // not computed: an empty field, never "nan"
    end_ = std::to_chars(end_, buf_ + sizeof buf_, v, std::chars_format::general, 17).ptr;
  }
  void integer(double v) {
    separate();
    if (std::isnan(v)) return;
    end_ = std::to_chars(end_, buf_ + sizeof buf_, static_cast<long long>(v)).ptr;
  }
  void text(const std::string& s) {
    separate();
    line_.append(buf_, end_);
    end_ = buf_;
    if (s.find_first_of(",\"\n") == std::string::npos) {
      line_ += s;
      return;
    }
    line_ += '"';  // RFC 4180: quoted, inner quotes doubled
    for (char c : s) line_.append(c == '"' ? 2 : 1, c);
    line_ += '"';
  }
  void write(std::FILE* f) {
    *end_++ = '\n';
    line_.append(buf_, end_);
    std::fwrite(line_.data(), 1, line_.size(), f);
    line_.clear();
    end_ = buf_;
    fields_ = 0;
  }

 private:
  void separate() {
    if (end_ > buf_ + sizeof buf_ - 64) {  // room for a number and its comma, always
      line_.append(buf_, end_);
      end_ = buf_;
    }
    if (fields_++ > 0) *end_++ = ',';
  }
  char buf_[8192];
  char* end_ = buf_;
  int fields_ = 0;
  std::string line_;
};
}  // namespace

ColumnGroup& Table::add(std::string name, std::string unit, std::string description,
                        std::vector<std::string> components, std::vector<std::string> headers) {
  if (components.size() != headers.size() || components.empty())
    throw std::logic_error("Table::add " + name + ": one header per component");
  ColumnGroup g;
  g.name = std::move(name);
  g.unit = std::move(unit);
  g.description = std::move(description);
  g.components = std::move(components);
  g.headers = std::move(headers);
  groups.push_back(std::move(g));
  return groups.back();
}

ColumnGroup& Table::add_scalar(std::string name, std::string unit, std::string description, std::string header) {
  std::string component = name;
  ColumnGroup& g = add(std::move(name), std::move(unit), std::move(description), {std::move(component)}, {std::move(header)});
  g.scalar = true;
  return g;
}

void Table::check() const {
  for (const ColumnGroup& g : groups) {
    const std::size_t have = g.text ? g.strings.size() : g.values.size() / g.width();
    if (have != rows || (!g.text && g.values.size() % g.width() != 0))
      throw std::logic_error("table group " + g.name + " has " + std::to_string(have) + " rows, the table " +
                             std::to_string(rows));
  }
}

Formats parse_formats(const std::vector<std::string>& names) {
  Formats f;
  f.csv = false;
  for (const std::string& n : names) {
    if (n == "csv") f.csv = true;
    else if (n == "mat") f.mat = true;
    else if (n == "h5") f.h5 = true;
    else throw std::invalid_argument("--format: unknown format \"" + n + "\" (csv, mat, h5)");
  }
  if (!f.csv && !f.mat && !f.h5) throw std::invalid_argument("--format: name at least one of csv, mat, h5");
  return f;
}

void write_table_csv(const std::string& path, const Table& t, const std::vector<bool>& keep) {
  t.check();
  if (!keep.empty() && keep.size() != t.rows) throw std::logic_error("write_table_csv: keep has the wrong length");
  write_file(path, [&](std::FILE* f) {
    std::string header;
    for (const ColumnGroup& g : t.groups)
      for (const std::string& h : g.headers) {
        if (!header.empty()) header += ',';
        header += h;
      }
    header += '\n';
    std::fwrite(header.data(), 1, header.size(), f);
    CsvRow row;
    for (std::size_t r = 0; r < t.rows; ++r) {
      if (!keep.empty() && !keep[r]) continue;
      for (const ColumnGroup& g : t.groups) {
        if (g.text) {
          row.text(g.strings[r]);
          continue;
        }
        const double* v = g.values.data() + r * g.width();
        for (std::size_t k = 0; k < g.width(); ++k) g.integer ? row.integer(v[k]) : row.number(v[k]);
      }
      row.write(f);
    }
  });
}

std::vector<std::string> write_data_files(const std::string& stem, const DataFile& f, const Formats& formats,
                                          const std::vector<bool>& csv_keep) {
  std::vector<std::string> wrote;
  if (formats.csv) {
    write_table_csv(stem + ".csv", f.data, csv_keep);
    wrote.push_back(stem + ".csv");
  }
  if (formats.mat) {
    write_table_mat(stem + ".mat", f);
    wrote.push_back(stem + ".mat");
  }
  if (formats.h5) {
    write_table_h5(stem + ".h5", f);
    wrote.push_back(stem + ".h5");
  }
  return wrote;
}

}  // namespace vff::reports
