#include "tests/half_check.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/half.h"

namespace vkpose::test {
namespace {
constexpr double kHalfUlpRel = 1.0 / 2048, kHalfSubnormal = 1.0 / 16777216;

double bound(double want, double slack) { return kHalfUlpRel * std::abs(want) + kHalfSubnormal + slack; }
}  // namespace

std::vector<float> round_to_half(const std::vector<float>& v) { return from_half(to_half(v)); }

std::vector<double> truncate_to_half(const std::vector<double>& v) {
  std::vector<double> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    // Toward zero: the nearest half, or its neighbour toward zero where rounding went away from zero.
    const float f = float(v[i]);
    uint16_t h = float_to_half(f);
    if (std::abs(half_to_float(h)) > std::abs(f) && (h & 0x7fff) != 0) --h;
    out[i] = half_to_float(h);
  }
  return out;
}

size_t half_mismatches(const std::vector<float>& got, const std::vector<double>& want, const std::vector<double>& slack) {
  size_t bad = 0;
  for (size_t i = 0; i < got.size(); ++i) bad += !(std::abs(got[i] - want[i]) <= bound(want[i], slack[i]));
  return bad;
}

void expect_half_close(const std::vector<float>& got, const std::vector<double>& want, const std::vector<double>& slack,
                       const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  ASSERT_EQ(slack.size(), want.size()) << what;
  size_t bad = 0, worst = 0;
  double worst_ratio = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    const double r = std::abs(got[i] - want[i]) / bound(want[i], slack[i]);
    if (!(r <= 1.0)) {
      ++bad;
      if (!(r <= worst_ratio)) worst_ratio = r, worst = i;
    }
  }
  EXPECT_EQ(bad, 0u) << what << ": worst element " << worst << " got " << got[worst] << " want " << want[worst]
                     << " (" << worst_ratio << "x the bound)";
}

void expect_half_close(const std::vector<float>& got, const std::vector<double>& want, double slack, const std::string& what) {
  expect_half_close(got, want, std::vector<double>(want.size(), slack), what);
}

void expect_bound_catches_truncation(const std::vector<double>& want, const std::vector<double>& slack, const std::string& what) {
  const std::vector<double> t = truncate_to_half(want);
  const size_t bad = half_mismatches(std::vector<float>(t.begin(), t.end()), want, slack);
  EXPECT_GT(bad, want.size() / 20) << what << ": a truncating conversion would pass the bound";
}

void expect_differs_from_f32(const std::vector<float>& half_run, const std::vector<float>& f32_run, const std::string& what) {
  ASSERT_EQ(half_run.size(), f32_run.size()) << what;
  size_t differ = 0;
  for (size_t i = 0; i < half_run.size(); ++i) differ += std::abs(half_run[i] - f32_run[i]) > 1e-5 * std::abs(f32_run[i]) + 1e-7;
  EXPECT_GT(differ, half_run.size() / 10) << what << ": the fp16 run matches the fp32 run (was anything stored as fp16?)";
}

}  // namespace vkpose::test
