// vff_bench --only output (bench_output.cpp): trajectory files of the paper scenario.
#pragma once

#include "closed_loop/model.hpp"

namespace vff::bench {

/// Simulates `m` (its own output grid, every diagnostic) and times writing its trajectory as
/// CSV, MAT and HDF5 (median of `runs`); prints each file's size and write time.
void bench_output(const Model& m, int runs);

}  // namespace vff::bench
