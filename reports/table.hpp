// A table of results as named, unit-annotated column groups, and the one place it is
// written as CSV, MAT or HDF5 (reports/README.md "Data files"). The numbers come computed:
// this layer only lays them out.
#pragma once

#include <cstddef>
#include <deque>
#include <string>
#include <utility>
#include <vector>

namespace vff::reports {

/// Columns that belong together (`q`: one per joint; `e_c`: six components): one dataset in
/// a MAT or HDF5 file (width × rows), `width` columns of a CSV file.
struct ColumnGroup {
  std::string name;         ///< dataset / variable name: a MATLAB identifier (q, e_c, V)
  std::string unit;         ///< "rad", "m (px, py, pz); 1 (wx, wy, wz)", "1"
  std::string description;  ///< one line
  std::vector<std::string> components;  ///< component names (q1, q2; px, …); one entry for a scalar
  std::vector<std::string> headers;     ///< the CSV header of each component ("q1 [rad]")
  bool integer = false;     ///< whole numbers: written as integers in CSV (still doubles in MAT/HDF5)
  bool text = false;        ///< strings (one per row, in `strings`) instead of numbers
  bool scalar = false;      ///< one quantity (add_scalar): a 1-D dataset in HDF5, not 1 × rows
  std::vector<double> values;           ///< rows × width, row-major; NaN: not computed (an empty CSV field)
  std::vector<std::string> strings;     ///< rows strings when `text`
  std::size_t width() const { return components.size(); }
};

/// Rows of column groups of equal length.
struct Table {
  std::deque<ColumnGroup> groups;  ///< a deque: add() keeps references to earlier groups valid
  std::size_t rows = 0;

  /// Appends a group of `components.size()` columns (filled row by row with add_row's values).
  ColumnGroup& add(std::string name, std::string unit, std::string description, std::vector<std::string> components,
                   std::vector<std::string> headers);
  /// A group with one column whose CSV header is `header`.
  ColumnGroup& add_scalar(std::string name, std::string unit, std::string description, std::string header);
  /// Throws std::logic_error unless every group holds `rows` rows.
  void check() const;
};

/// What a data file holds: the main table's groups as top-level datasets, further tables as
/// groups (HDF5) or structs (MAT) of their own, and string attributes (the completed scenario
/// as JSON, the vff version, the run's outcome).
struct DataFile {
  Table data;
  std::vector<std::pair<std::string, Table>> tables;  ///< e.g. {"events", …}
  std::vector<std::pair<std::string, std::string>> attributes;
};

/// The file formats of `--format` (several allowed).
struct Formats {
  bool csv = true, mat = false, h5 = false;
};
/// The accepted names ("csv", "mat", "h5") and what each is, for the CLI's help.
inline constexpr const char* kFormatHelp =
    "output formats, comma-separated: csv, mat (MATLAB 5, zlib-compressed: MATLAB, Octave, scipy.io.loadmat), h5 "
    "(HDF5, deflate-compressed, unit attributes: h5py, MATLAB h5read); reports/README.md";
/// Parses the names given to --format; throws std::invalid_argument (one line) on an unknown one.
Formats parse_formats(const std::vector<std::string>& names);

/// Writes `t` as CSV (header line, one line per row selected by `keep`, all rows if empty);
/// numbers with 17 significant digits, NaN as an empty field; complete or absent (write_file).
void write_table_csv(const std::string& path, const Table& t, const std::vector<bool>& keep = {});
/// MATLAB 5 file (zlib): each group a double matrix width × rows (text: a 1 × rows cell of
/// strings), each table a scalar struct of such fields, `units` and `descriptions` structs
/// naming each group's unit and meaning, each attribute a char row. Byte-deterministic.
void write_table_mat(const std::string& path, const DataFile& f);
/// HDF5 file: each group a dataset (width × rows, or rows for a scalar; deflate + shuffle)
/// with string attributes `units`, `description`, `components`; each table an HDF5 group of
/// such datasets; the attributes on the root group. Byte-deterministic (no time stamps).
void write_table_h5(const std::string& path, const DataFile& f);

/// Writes `stem`.csv / .mat / .h5 as `formats` asks; returns the names written (for the CLI's
/// "wrote …" line).
std::vector<std::string> write_data_files(const std::string& stem, const DataFile& f, const Formats& formats,
                                          const std::vector<bool>& csv_keep = {});

}  // namespace vff::reports
