// Summary statistics for timings and counts (latency reports, benchmarks).
#pragma once

#include <vector>

namespace foothold {

/// The q-quantile (q in [0, 1]) of `values` with linear interpolation between order
/// statistics; 0 for no values. Takes a copy: it sorts.
double quantile(std::vector<double> values, double q);

}  // namespace foothold
