#include "tests/reference_points.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace vkpose::test {

std::vector<double> ref_concat(const std::vector<RefConcatPart>& parts, int64_t rows) {
  int64_t width = 0;
  for (const RefConcatPart& p : parts) width += p.channels;
  std::vector<double> out(size_t(rows * width));
  int64_t col0 = 0;
  for (const RefConcatPart& p : parts) {
    for (int64_t r = 0; r < rows; ++r) {
      const int64_t src = p.index ? (*p.index)[r] : r;
      for (int64_t c = 0; c < p.channels; ++c) out[r * width + col0 + c] = (*p.x)[src * p.channels + c];
    }
    col0 += p.channels;
  }
  return out;
}

std::vector<double> ref_gather_max(const std::vector<float>& x, int64_t C, const std::vector<int32_t>& index,
                                   int64_t rows, int64_t K) {
  std::vector<double> out(size_t(rows * C), -INFINITY);
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t k = 0; k < K; ++k)
      for (int64_t c = 0; c < C; ++c)
        out[r * C + c] = std::max(out[r * C + c], double(x[index[r * K + k] * C + c]));
  return out;
}

std::vector<double> ref_relative_position(const std::vector<float>& xyz, const std::vector<int32_t>& index,
                                          int64_t rows, int64_t K) {
  std::vector<double> out(size_t(rows * K * 10));
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t k = 0; k < K; ++k) {
      const int64_t q = index[r * K + k];
      double* o = &out[(r * K + k) * 10];
      double d2 = 0;
      for (int j = 0; j < 3; ++j) {
        const double p = xyz[r * 3 + j], n = xyz[q * 3 + j];
        o[1 + j] = p - n;
        o[4 + j] = p;
        o[7 + j] = n;
        d2 += (p - n) * (p - n);
      }
      o[0] = std::sqrt(d2);
    }
  return out;
}

std::vector<double> ref_softmax_pool(const std::vector<float>& x, const std::vector<float>& s, int64_t rows, int64_t K,
                                     int64_t C) {
  std::vector<double> out(size_t(rows * C));
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t c = 0; c < C; ++c) {
      double m = -INFINITY;
      for (int64_t k = 0; k < K; ++k) m = std::max(m, double(s[(r * K + k) * C + c]));
      double sum = 0, acc = 0;
      for (int64_t k = 0; k < K; ++k) {
        const double e = std::exp(double(s[(r * K + k) * C + c]) - m);
        sum += e;
        acc += e * x[(r * K + k) * C + c];
      }
      out[r * C + c] = acc / sum;
    }
  return out;
}

std::vector<int32_t> random_indices(size_t n, int32_t upper, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> d(0, upper - 1);
  std::vector<int32_t> v(n);
  for (int32_t& i : v) i = d(rng);
  return v;
}

}  // namespace vkpose::test

namespace vkpose::test {

std::vector<double> channels_last(const std::vector<float>& cn, int64_t C, int64_t N) {
  std::vector<double> out(size_t(C * N));
  for (int64_t c = 0; c < C; ++c)
    for (int64_t n = 0; n < N; ++n) out[n * C + c] = cn[c * N + n];
  return out;
}

double expect_rms_close(const std::vector<float>& got, const std::vector<double>& want, double rel,
                        const std::string& what) {
  EXPECT_EQ(got.size(), want.size()) << what;
  if (got.size() != want.size() || want.empty()) return INFINITY;
  double ss = 0, worst = 0;
  size_t at = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    ss += want[i] * want[i];
    const double e = std::abs(double(got[i]) - want[i]);
    if (!(e <= worst)) worst = e, at = i;  // NaN becomes the worst
  }
  const double rms = std::sqrt(ss / double(want.size()));
  const double ratio = worst / rms;
  EXPECT_LE(ratio, rel) << what << ": max-abs error " << worst << " at " << at << " (got " << got[at] << ", want "
                        << want[at] << "), RMS " << rms;
  std::printf("  %-28s max-abs %.3g  RMS %.3g  ratio %.2e\n", what.c_str(), worst, rms, ratio);
  return ratio;
}

}  // namespace vkpose::test
