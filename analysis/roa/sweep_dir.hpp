// A sweep directory (MODEL.md §9): what made its samples.csv (the origin) and who is using it
// (the lock), so that a resume or a merge never mixes rows of two sweeps silently.
//
// Origin. Next to "<dir>/<stem>.csv", "<dir>/<stem>_origin.json" records everything that
// changes a sample: the completed scenario (Model::echo without `name` and `description`,
// which no sample depends on), the axes, the samples.csv header, output_dt and max_steps,
// and the shard. Its "sweep" field is a hash of all of that but the shard: 64-bit FNV-1a
// (offset basis 0xcbf29ce484222325, prime 0x100000001b3) of the compact JSON dump, keys
// sorted, of {"axes", "columns", "max_steps", "output_dt", "scenario"}, written
// "fnv1a64:<16 hex digits>". Shards of one sweep share it; the record names what differs.
//
// Lock. A running `vff roa sweep` and `vff roa merge` hold an flock on "<dir>/sweep.lock";
// the second one refuses at once (no waiting). The kernel drops the lock however the process
// ends, so a SIGKILL leaves no stale lock; the holder removes the file when it is done.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "closed_loop/model.hpp"
#include "roa/grid.hpp"

namespace vff::roa {

/// What made a samples.csv.
struct SweepOrigin {
  nlohmann::json scenario;        ///< Model::echo without name and description
  std::vector<std::string> axes;  ///< Axis::spec() of each axis
  std::string columns;            ///< the samples.csv header
  double output_dt = 0;           ///< [s]
  long max_steps = 0;
  Shard shard;                    ///< not part of hash()
  /// "fnv1a64:<16 hex digits>" of everything but the shard (see above).
  std::string hash() const;
  nlohmann::json to_json() const;
};

/// 64-bit FNV-1a of `bytes`.
std::uint64_t fnv1a64(const std::string& bytes);

/// The origin of a sweep of `m` over `axes` writing `columns` (samples_header).
SweepOrigin make_origin(const Model& m, const std::vector<Axis>& axes, const std::string& columns, double output_dt,
                        long max_steps, const Shard& shard);

/// "<dir>/<stem>_origin.json" for "<dir>/<stem>.csv".
std::string origin_path_for(const std::string& csv_path);

/// Writes the origin of csv_path atomically.
void write_origin(const std::string& csv_path, const SweepOrigin& o);

/// The recorded origin of csv_path; std::nullopt if it has none.
/// \throws std::invalid_argument (one line naming the file) for a file that is not an origin
std::optional<SweepOrigin> read_origin(const std::string& csv_path);

/// Empty if `recorded` and `now` are of the same sweep (the shard aside); otherwise the first
/// difference as one phrase, e.g. "max_steps differs (20000 recorded, 5000 now)" or
/// "scenario key simulation.t_end differs (3.0 recorded, 2.0 now)".
std::string origin_difference(const SweepOrigin& recorded, const SweepOrigin& now);

/// An exclusive, non-blocking flock on "<dir>/sweep.lock", held for the object's lifetime.
class DirectoryLock {
 public:
  /// `holder` names the command in the lock file (e.g. "vff roa sweep").
  /// \throws std::runtime_error "<dir>: in use by <holder of the lock> (<dir>/sweep.lock is
  /// locked); wait for it to finish or use another directory" when another holds it
  DirectoryLock(const std::string& dir, const std::string& holder);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;
  static std::string path_for(const std::string& dir);

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace vff::roa
