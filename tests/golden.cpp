#include "tests/golden.h"
#include "tests/test_data.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vkpose::test {

std::string tiny_dir() { return test_data_dir() + "/tiny"; }
std::string lm_dir() { return golden_lm_dir(); }

std::vector<float> channels_last(const FileTensor& t) {
  if (t.shape.size() < 3 || t.shape[0] != 1) throw std::runtime_error(t.name + ": expected [1, C, ...]");
  const int64_t c = t.shape[1], n = t.numel() / c;
  const std::vector<float> v = t.to_f32();
  std::vector<float> out(v.size());
  for (int64_t i = 0; i < n; ++i)
    for (int64_t k = 0; k < c; ++k) out[i * c + k] = v[k * n + i];
  return out;
}

void expect_parity(const std::vector<float>& got, const std::vector<float>& want, double rel, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  double sq = 0, max_err = 0;
  size_t worst = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    sq += double(want[i]) * want[i];
    double e = std::abs(double(got[i]) - want[i]);
    if (!(e <= max_err)) max_err = e, worst = i;  // NaN becomes the worst
  }
  const double rms = std::sqrt(sq / double(want.size()));
  EXPECT_LE(max_err, rel * rms) << what << ": max-abs error " << max_err << " at " << worst << " (got " << got[worst]
                                << ", want " << want[worst] << "), RMS " << rms << ", ratio " << max_err / rms;
  std::printf("[ parity ] %-28s max-abs %.3g  rms %.3g  ratio %.3g\n", what.c_str(), max_err, rms, max_err / rms);
}

}  // namespace vkpose::test
