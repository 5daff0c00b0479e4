// DataFile as a MATLAB 5 file through matio (reports/README.md "Data files").
#include <matio.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "output.hpp"
#include "table.hpp"

namespace vff::reports {

namespace {
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarFree>;

/// A char row (1 × length; 0 × 0 when empty). The text is ASCII (callers escape the rest).
Var char_row(const char* name, const std::string& s) {
  size_t dims[2] = {s.empty() ? 0u : 1u, s.size()};
  return Var(Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, s.empty() ? nullptr : const_cast<char*>(s.data()), 0));
}

/// A group's matrix (width × rows, column-major = the table's row-major layout) or its cell
/// row of strings.
Var group_var(const char* name, const ColumnGroup& g, std::size_t rows) {
  if (g.text) {
    size_t dims[2] = {1, rows};
    Var cell(Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
    if (!cell) return cell;
    for (std::size_t r = 0; r < rows; ++r) {
      Var s = char_row(nullptr, g.strings[r]);
      if (!s) return nullptr;
      Mat_VarSetCell(cell.get(), static_cast<int>(r), s.release());
    }
    return cell;
  }
  size_t dims[2] = {g.width(), rows};
  std::vector<double> copy = g.values;  // matio wants a mutable pointer; it copies (opt 0)
  return Var(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.empty() ? nullptr : copy.data(), 0));
}

/// A scalar struct whose fields `make(i)` creates (field names `names`).
template <class Make>
Var struct_var(const char* name, const std::vector<std::string>& names, Make make) {
  std::vector<const char*> fields;
  for (const std::string& n : names) fields.push_back(n.c_str());
  fields.push_back(nullptr);
  size_t dims[2] = {1, 1};
  Var s(Mat_VarCreateStruct2(name, 2, dims, fields.data()));
  if (!s) return s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    Var field = make(i);
    if (!field) return nullptr;
    Mat_VarSetStructFieldByName(s.get(), names[i].c_str(), 0, field.release());
  }
  return s;
}

std::vector<std::string> group_names(const Table& t) {
  std::vector<std::string> n;
  for (const ColumnGroup& g : t.groups) n.push_back(g.name);
  return n;
}

Var table_struct(const char* name, const Table& t) {
  return struct_var(name, group_names(t), [&](std::size_t i) { return group_var(nullptr, t.groups[i], t.rows); });
}

/// `units` or `descriptions`: a struct with one char field per group, and one nested struct
/// per table.
Var annotation_struct(const char* name, const DataFile& f, bool units) {
  std::vector<std::string> names = group_names(f.data);
  for (const auto& [tname, _] : f.tables) names.push_back(tname);
  const auto text = [units](const ColumnGroup& g) { return units ? g.unit : g.description; };
  return struct_var(name, names, [&](std::size_t i) {
    if (i < f.data.groups.size()) return char_row(nullptr, text(f.data.groups[i]));
    const Table& t = f.tables[i - f.data.groups.size()].second;
    return struct_var(nullptr, group_names(t), [&](std::size_t k) { return char_row(nullptr, text(t.groups[k])); });
  });
}
}  // namespace

void write_table_mat(const std::string& path, const DataFile& f) {
  f.data.check();
  for (const auto& [_, t] : f.tables) t.check();
  write_file_by_name(path, [&](const std::string& tmp) {
    // A fixed header (matio's default carries the date): the same run gives the same bytes.
    std::string header = "MATLAB 5.0 MAT-file, written by vff ";
    header += VFF_VERSION;
    struct MatClose {
      void operator()(mat_t* m) const { Mat_Close(m); }
    };
    std::unique_ptr<mat_t, MatClose> mat(Mat_CreateVer(tmp.c_str(), header.c_str(), MAT_FT_MAT5));
    if (!mat) throw OutputError(path + ": cannot create the MAT file");
    const auto put = [&](Var v, const std::string& what) {
      if (!v || Mat_VarWrite(mat.get(), v.get(), MAT_COMPRESSION_ZLIB) != 0)
        throw OutputError(path + ": cannot write variable " + what + " (disk full?)");
    };
    for (const ColumnGroup& g : f.data.groups) put(group_var(g.name.c_str(), g, f.data.rows), g.name);
    for (const auto& [name, t] : f.tables) put(table_struct(name.c_str(), t), name);
    put(annotation_struct("units", f, true), "units");
    put(annotation_struct("descriptions", f, false), "descriptions");
    for (const auto& [name, value] : f.attributes) put(char_row(name.c_str(), value), name);
    if (Mat_Close(mat.release()) != 0) throw OutputError(path + ": write failed when closing the MAT file");
  });
}

}  // namespace vff::reports
