#pragma once
// Order statistics for reports (latencies, detection delays).

#include <vector>

namespace craft {

/// The q-th percentile (0 <= q <= 100) with linear interpolation between order statistics,
/// numpy's default method; 0 for no values.
double percentile(std::vector<double> values, double q);

}  // namespace craft
