// A sweep directory's origin record and its lock (roa/sweep_dir.hpp).
#include "roa/sweep_dir.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "roa/samples_io.hpp"

namespace vff::roa {

namespace {

using nlohmann::json;

constexpr const char* kOriginSchema = "vff.sweep_origin/1";

/// A leaf value as the message shows it: the JSON text, cut to 60 characters.
std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

/// The first key path at which a and b differ ("" if they are equal); sets av, bv to the
/// values there (null for a key only one side has).
std::string first_difference(const json& a, const json& b, const std::string& path, json& av, json& bv) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : a.items()) {
      const std::string p = path.empty() ? k : path + "." + k;
      if (!b.contains(k)) {
        av = v;
        bv = nullptr;
        return p;
      }
      if (auto d = first_difference(v, b.at(k), p, av, bv); !d.empty()) return d;
    }
    for (const auto& [k, v] : b.items())
      if (!a.contains(k)) {
        av = nullptr;
        bv = v;
        return path.empty() ? k : path + "." + k;
      }
    return "";
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (size_t i = 0; i < a.size(); ++i)
      if (auto d = first_difference(a[i], b[i], path + "[" + std::to_string(i) + "]", av, bv); !d.empty()) return d;
    return "";
  }
  if (a.dump() == b.dump()) return "";
  av = a;
  bv = b;
  return path.empty() ? "(the whole scenario)" : path;
}

json hashed_part(const SweepOrigin& o) {
  return json{{"scenario", o.scenario}, {"axes", o.axes}, {"columns", o.columns}, {"output_dt", o.output_dt},
              {"max_steps", o.max_steps}};
}

[[noreturn]] void bad_origin(const std::string& path, const std::string& what) {
  throw std::invalid_argument(path + ": " + what + " (not a sweep origin record of this vff; remove the directory or use another)");
}

}  // namespace

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string SweepOrigin::hash() const {
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", static_cast<unsigned long long>(fnv1a64(hashed_part(*this).dump())));
  return buf;
}

json SweepOrigin::to_json() const {
  json j = hashed_part(*this);
  j["schema"] = kOriginSchema;
  j["sweep"] = hash();
  j["shard"] = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  return j;
}

SweepOrigin make_origin(const Model& m, const std::vector<Axis>& axes, const std::string& columns, double output_dt,
                        long max_steps, const Shard& shard) {
  SweepOrigin o;
  o.scenario = m.echo;
  o.scenario.erase("name");
  o.scenario.erase("description");
  for (const Axis& a : axes) o.axes.push_back(a.spec());
  o.columns = columns;
  o.output_dt = output_dt;
  o.max_steps = max_steps;
  o.shard = shard;
  return o;
}

std::string origin_path_for(const std::string& csv_path) {
  std::filesystem::path p(csv_path);
  const std::string stem = p.extension() == ".csv" ? p.stem().string() : p.filename().string();
  return (p.parent_path() / (stem + "_origin.json")).string();
}

void write_origin(const std::string& csv_path, const SweepOrigin& o) {
  io::write_atomically(origin_path_for(csv_path), o.to_json().dump(1) + "\n");
}

std::optional<SweepOrigin> read_origin(const std::string& csv_path) {
  const std::string path = origin_path_for(csv_path);
  if (!std::filesystem::exists(path)) return std::nullopt;
  json j;
  try {
    j = json::parse(io::read_file(path));
  } catch (const json::exception& e) {
    bad_origin(path, std::string("not JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("schema", json()) != kOriginSchema) bad_origin(path, "schema is not \"" + std::string(kOriginSchema) + "\"");
  SweepOrigin o;
  try {
    o.scenario = j.at("scenario");
    o.axes = j.at("axes").get<std::vector<std::string>>();
    o.columns = j.at("columns").get<std::string>();
    o.output_dt = j.at("output_dt").get<double>();
    o.max_steps = j.at("max_steps").get<long>();
    o.shard = parse_shard(j.at("shard").get<std::string>());
  } catch (const std::exception& e) {
    bad_origin(path, e.what());
  }
  if (j.value("sweep", std::string()) != o.hash()) bad_origin(path, "its \"sweep\" hash does not match its content (edited?)");
  return o;
}

std::string origin_difference(const SweepOrigin& r, const SweepOrigin& n) {
  auto two = [](const std::string& a, const std::string& b) { return " (" + a + " recorded, " + b + " now)"; };
  if (r.axes != n.axes) return "axes differ" + two(json(r.axes).dump(), json(n.axes).dump());
  if (r.columns != n.columns) return "samples.csv columns differ" + two(json(r.columns).dump(), json(n.columns).dump());
  if (json(r.output_dt).dump() != json(n.output_dt).dump())
    return "output_dt differs" + two(json(r.output_dt).dump(), json(n.output_dt).dump());
  if (r.max_steps != n.max_steps) return "max_steps differs" + two(std::to_string(r.max_steps), std::to_string(n.max_steps));
  json av, bv;
  if (auto key = first_difference(r.scenario, n.scenario, "", av, bv); !key.empty())
    return "scenario key " + key + " differs" + two(shown(av), shown(bv));
  if (r.hash() != n.hash()) return "sweep hash differs" + two(r.hash(), n.hash());  // not reached: every part is compared
  return "";
}

std::string DirectoryLock::path_for(const std::string& dir) { return (std::filesystem::path(dir) / "sweep.lock").string(); }

DirectoryLock::DirectoryLock(const std::string& dir, const std::string& holder) : path_(path_for(dir)) {
  // Open, lock, then check that the path still names the locked file: a holder that was
  // finishing may have removed it between our open and our flock (then lock the new one).
  for (int attempt = 0; attempt < 100; ++attempt) {
    fd_ = ::open(path_.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error(path_ + ": cannot create the lock file");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char buf[200] = {0};
      const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
      ::close(fd_);
      fd_ = -1;
      std::string who = n > 0 ? std::string(buf, static_cast<size_t>(n)) : std::string("another vff roa sweep or merge");
      while (!who.empty() && (who.back() == '\n' || who.back() == '\r')) who.pop_back();
      throw std::runtime_error(dir + ": in use by " + who + " (" + path_ +
                               " is locked); wait for it to finish or use another directory");
    }
    struct stat held {}, named {};
    if (::fstat(fd_, &held) == 0 && ::stat(path_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev) {
      const std::string text = holder + " (pid " + std::to_string(::getpid()) + ")\n";
      if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, text.data(), text.size(), 0) < 0) {
        // The holder's name is only for the message of the next one: the lock still holds.
      }
      return;
    }
    ::close(fd_);
    fd_ = -1;
  }
  throw std::runtime_error(path_ + ": cannot take the lock (the file keeps being replaced)");
}

DirectoryLock::~DirectoryLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still holding it: the next holder locks a new file
  ::close(fd_);
}

}  // namespace vff::roa
