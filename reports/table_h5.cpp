// DataFile as an HDF5 file (reports/README.md "Data files"): built in memory by HDF5's core
// driver, then written by write_file, so that it is complete or absent like every output.
#include <hdf5.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <vector>

#include "output.hpp"
#include "table.hpp"

namespace vff::reports {

namespace {
/// An HDF5 identifier closed by its own H5?close when it leaves scope.
class Id {
 public:
  Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() {
    if (id_ >= 0) close_(id_);
  }
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

class H5Writer {
 public:
  explicit H5Writer(std::string path) : path_(std::move(path)) {}

  void check(bool ok, const std::string& what) const {
    if (!ok) throw OutputError(path_ + ": HDF5: cannot " + what);
  }

  /// A variable-length UTF-8 string attribute `name` = `value` on `obj`.
  void attribute(hid_t obj, const char* name, const std::string& value) const {
    Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    check(type.ok() && H5Tset_size(type, H5T_VARIABLE) >= 0 && H5Tset_cset(type, H5T_CSET_UTF8) >= 0,
          "make a string type");
    Id space(H5Screate(H5S_SCALAR), H5Sclose);
    Id attr(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    const char* p = value.c_str();
    check(space.ok() && attr.ok() && H5Awrite(attr, type, &p) >= 0, std::string("write attribute ") + name);
  }

  /// The group's dataset in `where`: width × rows (rows for a scalar), deflate + shuffle.
  void dataset(hid_t where, const ColumnGroup& g, std::size_t rows) const {
    Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    check(dcpl.ok() && H5Pset_obj_track_times(dcpl, 0) >= 0, "make a dataset property list");
    const bool scalar = g.scalar;
    const hsize_t dims[2] = {scalar ? rows : g.width(), rows};
    const int rank = scalar ? 1 : 2;
    Id space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
    check(space.ok(), "make a dataspace for " + g.name);
    if (g.text) {
      Id type(H5Tcopy(H5T_C_S1), H5Tclose);
      check(type.ok() && H5Tset_size(type, H5T_VARIABLE) >= 0 && H5Tset_cset(type, H5T_CSET_UTF8) >= 0,
            "make a string type");
      Id ds(H5Dcreate2(where, g.name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
      std::vector<const char*> p;
      for (const std::string& s : g.strings) p.push_back(s.c_str());
      check(ds.ok() && (rows == 0 || H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) >= 0),
            "write dataset " + g.name);
      annotate(ds, g);
      return;
    }
    if (rows > 0) {  // one chunk along time up to 65,536 rows: compressed as a whole
      const hsize_t chunk[2] = {scalar ? std::min<hsize_t>(rows, 65536) : g.width(), std::min<hsize_t>(rows, 65536)};
      check(H5Pset_chunk(dcpl, rank, chunk) >= 0 && H5Pset_shuffle(dcpl) >= 0 && H5Pset_deflate(dcpl, 6) >= 0,
            "set compression for " + g.name);
    }
    // The table is row-major rows × width; the dataset component-major width × rows.
    std::vector<double> data(g.values.size());
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t k = 0; k < g.width(); ++k) data[k * rows + r] = g.values[r * g.width() + k];
    Id ds(H5Dcreate2(where, g.name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
    check(ds.ok() && (rows == 0 || H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0),
          "write dataset " + g.name);
    annotate(ds, g);
  }

  void table(hid_t where, const Table& t) const {
    for (const ColumnGroup& g : t.groups) dataset(where, g, t.rows);
  }

 private:
  void annotate(hid_t ds, const ColumnGroup& g) const {
    attribute(ds, "units", g.unit);
    attribute(ds, "description", g.description);
    std::string comps;
    for (const std::string& c : g.components) comps += (comps.empty() ? "" : ", ") + c;
    attribute(ds, "components", comps);
  }
  std::string path_;
};
}  // namespace

void write_table_h5(const std::string& path, const DataFile& f) {
  f.data.check();
  for (const auto& [_, t] : f.tables) t.check();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are ours to report, in one line
  const H5Writer w(path);
  std::vector<unsigned char> image;
  {
    Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    w.check(fapl.ok() && H5Pset_fapl_core(fapl, 1 << 20, 0) >= 0, "set up the in-memory file");
    // In memory only (no backing store); the name only has to be unique in this process.
    static std::atomic<unsigned> counter{0};
    const std::string name = "vff-memory-" + std::to_string(counter++) + ".h5";
    Id file(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose);
    w.check(file.ok(), "create the file");
    w.table(file, f.data);
    for (const auto& [tname, t] : f.tables) {
      Id gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
      w.check(gcpl.ok() && H5Pset_obj_track_times(gcpl, 0) >= 0, "make a group property list");
      Id group(H5Gcreate2(file, tname.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose);
      w.check(group.ok(), "create group " + tname);
      w.table(group, t);
    }
    for (const auto& [key, value] : f.attributes) w.attribute(file, key.c_str(), value);
    w.check(H5Fflush(file, H5F_SCOPE_GLOBAL) >= 0, "flush the file");
    const ssize_t n = H5Fget_file_image(file, nullptr, 0);
    w.check(n > 0, "read the file image");
    image.resize(static_cast<std::size_t>(n));
    w.check(H5Fget_file_image(file, image.data(), image.size()) == n, "read the file image");
  }
  write_file(path, [&](std::FILE* out) { std::fwrite(image.data(), 1, image.size(), out); });
}

}  // namespace vff::reports
