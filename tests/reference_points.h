// Plain C++ references of the point-cloud ops (gathers, neighbourhood encodings and pooling),
// row-major and channels-last like the engine.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vkpose::test {

// One part of a concatenation: `x` [rows or M, C]; with a non-empty `index`, row l is x[index[l]].
struct RefConcatPart {
  const std::vector<float>* x;
  int64_t channels;
  const std::vector<int32_t>* index = nullptr;
};
std::vector<double> ref_concat(const std::vector<RefConcatPart>& parts, int64_t rows);
// out[r, c] = max_k x[index[r*K + k], c]
std::vector<double> ref_gather_max(const std::vector<float>& x, int64_t C, const std::vector<int32_t>& index,
                                   int64_t rows, int64_t K);
// [R, K, 10]: [|p-q|, p-q, p, q], p = xyz[r], q = xyz[index[r*K + k]]
std::vector<double> ref_relative_position(const std::vector<float>& xyz, const std::vector<int32_t>& index,
                                          int64_t rows, int64_t K);
// y[r, c] = sum_k x[r,k,c] softmax_k(s[r,k,c])
std::vector<double> ref_softmax_pool(const std::vector<float>& x, const std::vector<float>& s, int64_t rows, int64_t K,
                                     int64_t C);
std::vector<int32_t> random_indices(size_t n, int32_t upper, uint32_t seed);  // uniform in [0, upper)

}  // namespace vkpose::test

namespace vkpose::test {

// Golden tensors are in PyTorch layout [1, C, N, (1)]: the engine's [N, C] is its transpose.
std::vector<double> channels_last(const std::vector<float>& cn, int64_t C, int64_t N);
// Parity against a golden tensor: fails unless max|got - want| <= rel * RMS(want); returns
// max|err| / RMS(want) for reporting.
double expect_rms_close(const std::vector<float>& got, const std::vector<double>& want, double rel,
                        const std::string& what);

}  // namespace vkpose::test
