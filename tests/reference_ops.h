// Plain C++ reference implementations (double accumulation) that the GPU kernels are tested
// against. Layouts match the engine: row-major, channels-last.
#pragma once
#include <cstdint>
#include <vector>

namespace vkpose::test {

// c[M,N] = a[M,K] * b[K,N] + bias; `abs_sum` (optional) gets sum_k |a*b| per element, the
// scale of the rounding error an fp32 kernel may make.
std::vector<double> ref_matmul(const std::vector<float>& a, const std::vector<float>& b, const std::vector<float>* bias,
                               int64_t M, int64_t N, int64_t K, std::vector<double>* abs_sum = nullptr);
// x [H,W,Cin], w [KH,KW,Cin,Cout] -> [OH,OW,Cout]; `pad` zeros top/left, `pad_end` bottom/right
std::vector<double> ref_conv2d(const std::vector<float>& x, const std::vector<float>& w, const std::vector<float>* bias,
                               int64_t H, int64_t W, int64_t Cin, int64_t KH, int64_t KW, int64_t Cout, int stride,
                               int pad, int pad_end, int64_t* OH, int64_t* OW, std::vector<double>* abs_sum = nullptr);
double ref_relu(double x);
double ref_leaky_relu(double x, double slope);
double ref_gelu(double x);  // exact: 0.5 x (1 + erf(x / sqrt 2))
std::vector<double> ref_layer_norm(const std::vector<float>& x, const std::vector<float>& g, const std::vector<float>& b,
                                   int64_t rows, int64_t C, double eps);
std::vector<double> ref_softmax(const std::vector<float>& x, int64_t rows, int64_t C);

}  // namespace vkpose::test
