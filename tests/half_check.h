// Checks of fp16-stored results (fp16 storage, fp32 arithmetic) against double references:
//   |got - want| <= 2^-11 |want| + 2^-24 + slack,
// the output's own rounding to fp16 (half an ulp: 2^-11 relative, 2^-25 absolute near zero, made
// 2^-24 for the subnormal range) plus `slack` for the fp32 arithmetic before it. Inputs are
// rounded to fp16 before the reference sees them, so the reference computes what the kernel was
// given. The same bound fails a conversion that truncates instead of rounding (up to a whole ulp,
// 2^-10) on random data (half_check_catches_truncation).
#pragma once
#include <string>
#include <vector>

namespace vkpose::test {

std::vector<float> round_to_half(const std::vector<float>& v);      // what an fp16 tensor holds
std::vector<double> truncate_to_half(const std::vector<double>& v);  // a wrong conversion: toward zero
// Elements outside the bound (slack[i] per element, or `slack` for all).
size_t half_mismatches(const std::vector<float>& got, const std::vector<double>& want, const std::vector<double>& slack);
void expect_half_close(const std::vector<float>& got, const std::vector<double>& want, const std::vector<double>& slack,
                       const std::string& what);
void expect_half_close(const std::vector<float>& got, const std::vector<double>& want, double slack, const std::string& what);
// The test of the test: a kernel that truncated to fp16 would fail the bound (more than 5 % of
// `want` outside it).
void expect_bound_catches_truncation(const std::vector<double>& want, const std::vector<double>& slack, const std::string& what);
// fp16 storage really happened: `half_run` differs from the fp32 run of the same graph by more
// than fp32 rounding somewhere.
void expect_differs_from_f32(const std::vector<float>& half_run, const std::vector<float>& f32_run, const std::string& what);

}  // namespace vkpose::test
