// The grid of a region sweep (MODEL.md §9): 1–3 named axes of equally spaced initial
// conditions, sample indices in row-major order, and shards of the grid.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace vff::roa {

/// One axis of the sweep: `count` equally spaced values from `min` to `max` (both included).
struct Axis {
  std::string name;  ///< an initial-condition parameter; letters, digits, '_' and '.'
  double min = 0, max = 1;
  int count = 2;     ///< ≥ 2
  /// The i-th value, i in [0, count): min + i·spacing(), and exactly `max` at i = count − 1.
  double value(int i) const;
  /// (max − min) / (count − 1).
  double spacing() const;
  /// The spec that parse_axis reads back: NAME:MIN:MAX:COUNT, numbers with 17 digits.
  std::string spec() const;
};

/// Reads NAME:MIN:MAX:COUNT (the CLI's --axis), e.g. "theta_ee:-3.14:3.14:41". MIN and MAX
/// are decimals or [-][a*]pi[/b] as in scenario files ("theta_ee:-pi/2:pi/2:41").
/// \throws std::invalid_argument with a one-line message naming the spec, e.g.
///   axis "x:1:0:5": MAX must be > MIN, got MIN = 1, MAX = 0
Axis parse_axis(const std::string& spec);

/// \return empty if `axes` can span a sweep (1–3 axes, each valid, names distinct and not a
/// result column); otherwise a one-line message.
std::string validate_axes(const std::vector<Axis>& axes);

/// \return the number of samples of the grid: the product of the counts.
std::int64_t grid_size(const std::vector<Axis>& axes);
/// \return the per-axis indices of sample `index` (row-major: the last axis varies fastest).
/// \pre 0 ≤ index < grid_size(axes)
std::vector<int> grid_indices(const std::vector<Axis>& axes, std::int64_t index);
/// \return the axis values of sample `index`, in the order of `axes`.
/// \pre 0 ≤ index < grid_size(axes)
std::vector<double> grid_values(const std::vector<Axis>& axes, std::int64_t index);

/// A deterministic share of a sweep: the samples with index % count == index_of_shard.
/// Shards 0/N … N−1/N partition the grid; merge_shards joins their files.
struct Shard {
  int index = 0, count = 1;
  bool contains(std::int64_t sample) const { return sample % count == index; }
};
/// Reads I/N (the CLI's --shard) with 0 ≤ I < N. \throws std::invalid_argument (one line).
Shard parse_shard(const std::string& spec);

}  // namespace vff::roa
