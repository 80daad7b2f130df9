#include "src/metrics/numpy_sum.h"

namespace vkpose {

// numpy/core/src/umath/loops_utils.h.src pairwise_sum: blocks of 128 with 8 accumulators.
double numpy_sum(const double* a, size_t n) {
  if (n < 8) {
    double s = 0.;  // numpy starts from -0.0 for an empty reduction's identity; 0 here
    for (size_t i = 0; i < n; ++i) s += a[i];
    return s;
  }
  if (n <= 128) {
    double r[8];
    for (int j = 0; j < 8; ++j) r[j] = a[j];
    size_t i = 8;
    for (; i < n - (n % 8); i += 8)
      for (int j = 0; j < 8; ++j) r[j] += a[i + j];
    double s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) s += a[i];
    return s;
  }
  size_t n2 = n / 2;
  n2 -= n2 % 8;
  return numpy_sum(a, n2) + numpy_sum(a + n2, n - n2);
}

}  // namespace vkpose
