// The one number syntax of vff's inputs: scenario files, scenario overrides and sweep axes.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vff {

/// Reads a number as scenario files write them (models/README.md "Numbers").
///
/// Accepted, after blanks (spaces, tabs) at both ends are dropped:
///   - a decimal `[+-]D[.D][(e|E)[+-]D]` or `[+-].D[(e|E)[+-]D]` (D: one or more digits),
///   - a multiple of π, `[-][a*]pi[/b]` with a, b unsigned decimals as above (no sign);
///     blanks are allowed between `-` and the rest and around `*` and `/`, nowhere else.
/// Nothing else is a number: `2pi`, `pi*2`, `1/2`, `inf`, `nan`, `0x10`, `+-3`, `pi/0`,
/// inner blanks in a decimal (`1 0`) and values that overflow to ±∞ are rejected.
///
/// @param text  the number as written
/// @return the value (finite), or std::nullopt if `text` is not a number of this syntax
std::optional<double> parse_number(std::string_view text);

/// Fields of one CSV line (RFC 4180 quotes; no line breaks inside fields): the scenario's
/// data files (a target path) and vff's own CSV outputs read back.
std::vector<std::string> split_csv(const std::string& line);

}  // namespace vff
