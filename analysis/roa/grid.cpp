// Axes, the grid and shards of a sweep (MODEL.md §9).
#include "roa/grid.hpp"

#include <cmath>
#include <set>
#include <stdexcept>

#include "roa/samples_io.hpp"

namespace vff::roa {

using io::dquote;
using io::is_reserved;
using io::parse_int;
using io::parse_real;
using io::split;
using io::valid_name;

namespace {
constexpr int kMaxCount = 1000000;                  ///< samples per axis
constexpr std::int64_t kMaxGrid = 100000000;        ///< samples per grid
}  // namespace

double Axis::value(int i) const {
  if (i == count - 1) return max;
  return min + static_cast<double>(i) * spacing();
}

double Axis::spacing() const { return (max - min) / static_cast<double>(count - 1); }

std::string Axis::spec() const {
  return name + ":" + detail::format_number(min) + ":" + detail::format_number(max) + ":" + std::to_string(count);
}

Axis parse_axis(const std::string& spec) {
  const std::string head = "axis " + dquote(spec) + ": ";
  const auto parts = split(spec, ':');
  if (parts.size() != 4) throw std::invalid_argument(head + "expected NAME:MIN:MAX:COUNT, e.g. theta_ee:-pi/2:pi/2:41");
  Axis a;
  a.name = parts[0];
  if (!valid_name(a.name))
    throw std::invalid_argument(head + "NAME must start with a letter or '_' and hold only letters, digits, '_' and '.', got " +
                                dquote(a.name));
  if (is_reserved(a.name)) throw std::invalid_argument(head + "NAME " + dquote(a.name) + " is a column of samples.csv");
  const auto lo = parse_real(parts[1]), hi = parse_real(parts[2]);
  if (!lo) throw std::invalid_argument(head + "MIN must be a finite number (or [-][a*]pi[/b]), got " + dquote(parts[1]));
  if (!hi) throw std::invalid_argument(head + "MAX must be a finite number (or [-][a*]pi[/b]), got " + dquote(parts[2]));
  if (!(*hi > *lo)) throw std::invalid_argument(head + "MAX must be > MIN, got MIN = " + parts[1] + ", MAX = " + parts[2]);
  const auto n = parse_int(parts[3]);
  if (!n || *n < 2) throw std::invalid_argument(head + "COUNT must be an integer >= 2, got " + dquote(parts[3]));
  if (*n > kMaxCount)
    throw std::invalid_argument(head + "COUNT must be <= " + std::to_string(kMaxCount) + ", got " + parts[3]);
  a.min = *lo;
  a.max = *hi;
  a.count = static_cast<int>(*n);
  return a;
}

std::string validate_axes(const std::vector<Axis>& axes) {
  if (axes.empty() || axes.size() > 3) return "a sweep needs 1 to 3 axes, got " + std::to_string(axes.size());
  std::set<std::string> seen;
  double n = 1;
  for (const Axis& a : axes) {
    const std::string head = "axis " + dquote(a.name) + ": ";
    if (!valid_name(a.name)) return head + "the name must start with a letter or '_' and hold only letters, digits, '_' and '.'";
    if (is_reserved(a.name)) return head + "the name is a column of samples.csv";
    if (!seen.insert(a.name).second) return head + "appears twice";
    if (!std::isfinite(a.min) || !std::isfinite(a.max) || !(a.max > a.min))
      return head + "needs finite MIN < MAX, got MIN = " + detail::format_number(a.min) + ", MAX = " + detail::format_number(a.max);
    if (a.count < 2 || a.count > kMaxCount)
      return head + "COUNT must be in [2, " + std::to_string(kMaxCount) + "], got " + std::to_string(a.count);
    n *= a.count;
  }
  if (n > static_cast<double>(kMaxGrid))
    return "the grid has " + detail::format_number(n) + " samples, more than the limit " + std::to_string(kMaxGrid);
  return "";
}

std::int64_t grid_size(const std::vector<Axis>& axes) {
  std::int64_t n = 1;
  for (const Axis& a : axes) n *= a.count;
  return n;
}

std::vector<int> grid_indices(const std::vector<Axis>& axes, std::int64_t index) {
  std::vector<int> ij(axes.size());
  for (size_t a = axes.size(); a-- > 0;) {
    ij[a] = static_cast<int>(index % axes[a].count);
    index /= axes[a].count;
  }
  return ij;
}

std::vector<double> grid_values(const std::vector<Axis>& axes, std::int64_t index) {
  const auto ij = grid_indices(axes, index);
  std::vector<double> x(axes.size());
  for (size_t a = 0; a < axes.size(); ++a) x[a] = axes[a].value(ij[a]);
  return x;
}

Shard parse_shard(const std::string& spec) {
  const std::string head = "shard " + dquote(spec) + ": ";
  const auto parts = split(spec, '/');
  const auto i = parts.size() == 2 ? parse_int(parts[0]) : std::nullopt;
  const auto n = parts.size() == 2 ? parse_int(parts[1]) : std::nullopt;
  if (!i || !n) throw std::invalid_argument(head + "expected I/N with integers 0 <= I < N, e.g. 0/4");
  if (*n < 1 || *n > kMaxGrid) throw std::invalid_argument(head + "N must be >= 1, got " + parts[1]);
  if (*i < 0 || *i >= *n) throw std::invalid_argument(head + "I must be in [0, N), got I = " + parts[0] + ", N = " + parts[1]);
  return Shard{static_cast<int>(*i), static_cast<int>(*n)};
}

}  // namespace vff::roa
