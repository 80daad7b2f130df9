// numpy's pairwise summation (np.sum / np.mean of a contiguous float64 array), so that metric
// values agree with the Python tools to the last bits.
#pragma once
#include <cstddef>
#include <vector>

namespace vkpose {

double numpy_sum(const double* a, size_t n);
inline double numpy_sum(const std::vector<double>& a) { return numpy_sum(a.data(), a.size()); }
inline double numpy_mean(const std::vector<double>& a) { return numpy_sum(a) / double(a.size()); }

}  // namespace vkpose
