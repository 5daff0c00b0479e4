// vff_bench --only cluster (bench_cluster.cpp): the 41×41 sweep on threads and MPI ranks.
#pragma once

namespace vff::bench {

/// Times the paper's 41×41 region slice `runs` times per configuration and prints the table,
/// the per-sample cost distribution and the strong-scaling projection (minutes).
void bench_cluster(int runs);

}  // namespace vff::bench
